#pragma once
// Shadows the coarse geometry predicts (our addition to SPEC §7's adaptive mask). A segment's
// BSE shadow is where the specimen hides that segment from a surface point; the adaptive mask
// drops only pairs much darker than the model predicts (|F − b| ≥ α·|d_i|), so a penumbra
// that hides less than about α of the segment passes it, and from step 1000 to 2000 there is
// no mask at all. The L1 loss then explains those dark pixels by steep surfaces: a skirt
// grows from a tall particle toward its shadows. Measured on the simulated pollen
// (bench/README.md "Accuracy"): training on the same images without their shadows gives a
// far smaller Chamfer distance. So each view's own coarse depth map, meshed as a height field, is
// ray-cast toward each segment (the sampler of the simulator's soft shadows, with an annular
// detector of the default geometry at the dataset's azimuths), and the (pixel, segment)
// pairs it predicts hidden leave L_BSE from the step BSE enters.
#include <algorithm>
#include <cstdint>
#include <string_view>
#include <vector>

namespace semfield {

struct TrainingScene;

struct PredictedShadowOptions {
  bool enabled = true;
  int grid = 256;              // samples along each view's longer side (a stride over its pixels)
  int rays = 16;               // shadow rays per segment and sample
  double max_occluded = 0.02;  // a pair whose predicted hidden fraction exceeds this is shadowed
  int dilation = 1;            // grid cells a predicted shadow is widened by (coarse-depth error)

  void Check(std::string_view prefix = {}) const;
};

// One view's prediction on its grid: bit i of a cell is set when segment i is shadowed.
struct PredictedShadowMap {
  int stride = 0, width = 0, height = 0;  // grid; stride 0: no prediction
  std::vector<std::uint32_t> segments_shadowed;

  bool Empty() const { return stride == 0; }
  // The bits of the grid cell nearest to pixel (col, row) of the view.
  std::uint32_t At(int col, int row) const {
    if (Empty()) return 0;
    const int c = std::min((col + stride / 2) / stride, width - 1);
    const int r = std::min((row + stride / 2) / stride, height - 1);
    return segments_shadowed[static_cast<std::size_t>(r) * width + c];
  }
};

// Fills views[v].predicted_shadow of every view with BSE images and coarse depth.
void PredictShadows(TrainingScene& scene, const std::vector<double>& segment_azimuths_deg,
                    const PredictedShadowOptions& options);

// Of all (grid cell with coarse depth, segment) pairs of the scene, the fraction predicted
// shadowed (for the log).
double PredictedShadowFraction(const TrainingScene& scene, int segments);

}  // namespace semfield
