#pragma once
// The settings of `semfield reconstruct` as dotted keys (train.steps, loss.bse, ...), read
// from a YAML file and from key=value overrides. The library sees only the structs.
#include <filesystem>
#include <string>

#include "semfield/mesh/extract.h"
#include "semfield/train/reconstruction_options.h"

namespace semfield::cli {

struct ReconstructConfig {
  ReconstructionOptions train;  // train.weights must be set (the dataset's class defaults)
  ExtractionOptions extract;
  int checkpoint_every = 500;  // steps between checkpoints (0: only at the end and on Ctrl-C)
  int log_every = 50;          // steps between progress lines
  // Per-view output maps (SPEC §8) at every n-th pixel; 0: none. Rendering all 37 views at
  // full size costs about as much as a few hundred training steps.
  int view_map_stride = 1;
  // Drop the mesh's connected components that no view sees (the ray through every second
  // pixel of every view meets them nowhere first): surfaces the field forms inside the solid,
  // where rays end and nothing trains it, and the underside of the substrate.
  bool drop_unseen = true;
};

// Nested maps are flattened to dotted keys. Unknown keys and bad values are InputErrors
// naming the file and the key.
void ApplyConfigFile(ReconstructConfig& config, const std::filesystem::path& path);
// "key=value"; the error names the key and lists the valid keys when it is unknown.
void ApplyOverride(ReconstructConfig& config, const std::string& assignment);
// Every key with its current value, as YAML (written next to the results).
std::string DumpConfig(ReconstructConfig& config);

}  // namespace semfield::cli
