// Feeds arbitrary text to the scene.yaml reader: a manifest that passes its Check, or an
// InputError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_support.h"
#include "semfield/core/error.h"
#include "semfield/io/manifest.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const semfield::Manifest manifest = semfield::ParseManifest(
        std::string_view(reinterpret_cast<const char*>(data), size), "scene.yaml");
    manifest.Check();
  } catch (const semfield::InputError&) {
  }
  return 0;
}
