// Feeds arbitrary bytes to the npy and npz readers: they must either parse or throw
// InputError, never crash, hang or read out of bounds.
#include <cstddef>
#include <cstdint>
#include <span>

#include "semfield/core/error.h"
#include "semfield/io/npz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  try {
    const semfield::NpyArray array = semfield::ParseNpy(bytes, "fuzz");
    if (array.shape.size() == 2) (void)semfield::ToFloatImage(array, "fuzz");
  } catch (const semfield::InputError&) {
  }
  try {
    for (const auto& [name, array] : semfield::ParseNpz(bytes, "fuzz")) {
      if (array.shape.size() == 2 && array.ElementCount() < (1 << 22))
        (void)semfield::ToFloatImage(array, name);
    }
  } catch (const semfield::InputError&) {
  }
  return 0;
}
