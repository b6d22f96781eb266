// Feeds arbitrary text to the reconstruct config reader (--config) and checks the result as
// the command does: settings in range, or an InputError naming the key.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "semfield/core/error.h"
#include "semfield/pipeline/settings.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  semfield::ReconstructionOptions options;
  options.training.weights = semfield::LossWeights{};
  try {
    semfield::ApplyConfigText(options, std::string_view(reinterpret_cast<const char*>(data), size),
                              "config.yaml");
    options.Check();
    (void)semfield::DumpConfig(options);
  } catch (const semfield::InputError&) {
  }
  return 0;
}
