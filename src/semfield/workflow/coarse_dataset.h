#pragma once
// `semfield coarse` as one call: a dataset (cameras and images, as `semfield import` writes
// it, or any other) with coarse geometry from its own images (docs/coarse.md), written into
// another dataset folder: every view's depth_map and conf_map, the estimated segment
// azimuths in scene.yaml, and coarse/ (the fused mesh, coarse.json with what each stage
// found and took).
#include <filesystem>

#include <nlohmann/json_fwd.hpp>

#include "semfield/coarse/coarse_geometry.h"

namespace semfield {

struct CoarseDatasetOptions {
  CoarseOptions coarse;
  bool overwrite = false;  // the output folder contract of docs/reliability.md

  void Check() const { coarse.Check(); }
};

struct CoarseDatasetSummary {
  std::filesystem::path input, output;  // absolute
  int views = 0;
  CoarseReport report;
  CoarseOptions options;
  double seconds = 0;

  nlohmann::json ToJson() const;  // coarse/coarse.json
  std::string BriefReport() const;
};

// InputError naming the file or setting: an unreadable dataset, `output` the same folder as
// `input`, another command's folder without `overwrite`, what BuildCoarseGeometry refuses.
CoarseDatasetSummary CoarseDataset(const std::filesystem::path& input,
                                   const std::filesystem::path& output,
                                   const CoarseDatasetOptions& options);

}  // namespace semfield
