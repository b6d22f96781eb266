// Feeds arbitrary bytes to the readers of calibrated cameras: the first byte picks a COLMAP
// text model (the rest up to a NUL byte is cameras.txt, after it images.txt) or an Agisoft
// Metashape camera export (XML). Cameras, or an InputError.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_support.h"
#include "semfield/acquisition/calibrated_cameras.h"
#include "semfield/core/error.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  semfield::fuzz::LimitMemory();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto& scratch = semfield::fuzz::Scratch();
  const std::span<const std::uint8_t> rest(data + 1, size - 1);
  try {
    if (data[0] % 2 == 0) {
      const auto nul = std::find(rest.begin(), rest.end(), 0);
      semfield::fuzz::WriteBytes(scratch / "cameras.txt", std::span(rest.begin(), nul));
      semfield::fuzz::WriteBytes(scratch / "images.txt",
                                 std::span(nul == rest.end() ? nul : nul + 1, rest.end()));
      (void)semfield::ReadColmapModel(scratch);
    } else {
      semfield::fuzz::WriteBytes(scratch / "cameras.xml", rest);
      (void)semfield::ReadMetashapeCameras(scratch / "cameras.xml");
    }
  } catch (const semfield::InputError&) {
  }
  return 0;
}
