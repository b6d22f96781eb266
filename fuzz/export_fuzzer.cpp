// Feeds arbitrary bytes to the reader of exports without metadata (PNG, JPEG, BMP; TIFFs have
// their own target), named as each format: an image or an InputError, nothing else, and no
// allocation of what a header merely declares.
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_support.h"
#include "semfield/acquisition/image_files.h"
#include "semfield/core/error.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  semfield::fuzz::LimitMemory();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  for (const char* name : {"image.png", "image.jpg", "image.bmp"}) {
    const auto path = semfield::fuzz::Scratch() / name;
    semfield::fuzz::WriteBytes(path, std::span(data, size));
    try {
      (void)semfield::ReadImageFile(path);
    } catch (const semfield::InputError&) {
    }
  }
  return 0;
}
