// Feeds arbitrary bytes to the BSE/SE image reader as the dataset uses it (decode, then the
// SPEC §2 preparation): a grey image or an InputError, nothing else.
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_support.h"
#include "semfield/core/error.h"
#include "semfield/io/image_file.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  semfield::fuzz::LimitMemory();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const semfield::ByteImage image = semfield::DecodeGreyImage(
        std::span(reinterpret_cast<const std::byte*>(data), size), "fuzz.png");
    (void)semfield::PrepareBseImage(image);
  } catch (const semfield::InputError&) {
  }
  return 0;
}
