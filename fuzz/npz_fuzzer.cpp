// Feeds arbitrary bytes to the npy and npz readers: they must either parse or throw
// InputError, never crash, hang, read out of bounds or allocate what the header declares
// beyond the memory limit.
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_support.h"
#include "semfield/core/error.h"
#include "semfield/io/npz.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  semfield::fuzz::LimitMemory();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  try {
    const semfield::NpyArray array = semfield::ParseNpy(bytes, "fuzz");
    if (array.shape.size() == 2) (void)semfield::ToFloatImage(array, "fuzz");
  } catch (const semfield::InputError&) {
  }
  try {
    for (const auto& [name, array] : semfield::ParseNpz(bytes, "fuzz")) {
      if (array.shape.size() == 2) (void)semfield::ToFloatImage(array, name);
      if (array.shape.size() == 2) (void)semfield::ToMatrix(array, name, 3, 4);
    }
  } catch (const semfield::InputError&) {
  }
  return 0;
}
