#pragma once
// What `semfield info` tells about a dataset: the facts and anything suspicious.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "semfield/io/dataset.h"

namespace semfield {

struct ViewReport {
  int index = 0;
  bool has_bse = false;
  bool has_se = false;
  double depth_coverage = 0;      // fraction of pixels with coarse depth
  double mean_confidence = 0;     // over pixels with depth
  double tilt_deg = 0;            // angle between this view's axis and the mean axis
  double saturated_fraction = 0;  // BSE pixels at 0 or 255, worst segment
  // Coarse depth pixels whose point is outside the bounds of every point (outliers; the
  // substrate beyond the views' common field is outside the scene box by design).
  std::int64_t depth_outside_box = 0;
};

struct DatasetReport {
  std::vector<ViewReport> views;
  int bse_views = 0;
  std::optional<SceneBox> scene_box;  // unknown for cameras only without scene.yaml's box
  bool scene_box_from_manifest = false;
  std::vector<std::string> warnings;  // suspicious, not invalid
};

DatasetReport InspectDataset(const Dataset& dataset);

}  // namespace semfield
