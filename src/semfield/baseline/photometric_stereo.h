#pragma once
// Baseline "single-view BSE photometric stereo" of SPEC §11: surface slopes of one view from
// its K ≥ 3 segment images at their known azimuths, integrated to a height field with
// Frankot–Chellappa, anchored to the view's coarse depth and triangulated.
//
// Slopes. In the §6 camera frame (x right, y up in the image, z toward the detector) a
// height field h(x, y) toward the detector has the normal ∝ (−s_x, −s_y, 1), s = ∇h. With
// the normalised segment signals r_i = b_i / mean_j b_j (which cancels the material's
// brightness) the §6 model, linearised at the flat normal, is
//   r_i ≈ r_i⁰ + A_i·s,   A_i = −k·(cos φ_i, sin φ_i) for equal segments,
// brighter in a segment the surface is tilted toward. s is the least-squares solution over
// all K segments; for 4Q at 90° spacing it is the difference-over-sum of opposite segments
// (sum over all four). The linearisation (r⁰, A) comes from physics, not from any truth:
// BseForwardModel and its dF/dn at the flat normal with the Φ̄ that the default detector
// geometry implies (physics/detector.h: Lambertian segment response, default brightness
// and dark offset), with all segment gains equal, since a user does not know them. For
// those defaults k = d/(c + e) ≈ 0.55, and the ratio stays nearly linear in the slope
// (it is exactly linear without a dark offset): the slope is underestimated by ~2 % at
// 27° and ~6 % at 45°.
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "semfield/core/image.h"
#include "semfield/core/triangle_mesh.h"
#include "semfield/io/dataset.h"
#include "semfield/physics/bse_model.h"

namespace semfield {

struct PhotometricStereoOptions {
  int view = 0;  // 1-based view index; 0: the top view (TopView below)
  // A pixel whose mean segment intensity (0..1, after the SPEC §2 blur) is below this has no
  // signal (nothing backscatters there) and is dropped.
  double min_signal = 0.02;
  // Slopes are clipped to this length: the §6 model holds for θ < 60° only (tan 60° = √3),
  // and shadows, which the model does not know, would otherwise give arbitrary slopes.
  double max_slope = 1.7320508075688772;

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

// The §6 model linearised at the flat normal, for normalised signals.
struct BseLinearisation {
  std::vector<double> flat;                        // r_i⁰
  std::vector<Eigen::Vector2d> slope_gain;         // A_i = ∂r_i/∂(s_x, s_y)
  Eigen::Matrix<double, 2, Eigen::Dynamic> solve;  // (AᵀA)⁻¹Aᵀ
  double gain = 0;                                 // k: mean |A_i|

  int SegmentCount() const { return static_cast<int>(flat.size()); }
};

// Φ of a nominal detector at these azimuths: the default DetectorGeometry and
// SimulatedBseOptions (brightness, tilt polynomial), the mean of the default dark offsets and
// equal gains for every segment.
BseParameters NominalBseParameters(const std::vector<double>& segment_azimuths_deg);

// Throws InputError if the segments do not constrain both slope components (fewer than
// two independent azimuths, e.g. two opposite segments).
BseLinearisation LineariseBseResponse(const BseForwardModel& model, const BseParameters& params);

struct SlopeField {
  FloatImage slope_x, slope_y;  // ∂h/∂x (image right), ∂h/∂y (image up); 0 where masked
  ByteImage signal;             // 1 where the pixel has signal
};

// Per-pixel least-squares slopes from K preprocessed segment images (SPEC §2: blurred,
// [0, 1]; io/image.h PrepareBseImage).
SlopeField EstimateSlopes(std::span<const FloatImage> segments, const BseLinearisation& model,
                          const PhotometricStereoOptions& options);

// The view whose viewing direction is closest to the mean of all BSE views' directions: the
// untilted view of a symmetric tilt series (view 10 of the SPEC §1 plan). The mean rather
// than world "down", which a Metashape frame does not define. Throws if no view has BSE.
int TopView(const Dataset& dataset);

struct PhotometricStereoResult {
  TriangleMesh mesh;  // world, scene units, facing the camera
  int view = 0;       // 1-based
  FloatImage height;  // toward the detector, scene units, relative to `reference_depth`; NaN
                      // where dropped
  double reference_depth = 0;  // z-depth of h = 0
  // Anchored to the view's coarse depth; false: to the world origin (no coarse depth).
  bool anchored_to_coarse_depth = true;
  double pixel_size_x = 0, pixel_size_y = 0;  // scene units (pinhole: at the box centre)
  double gain = 0;                            // k of the linearisation
  std::int64_t pixels = 0, signal_pixels = 0, mesh_pixels = 0;
  double seconds_slopes = 0, seconds_integration = 0, seconds_meshing = 0;
};

// The whole baseline on one view of `dataset` (which must have BSE images there).
PhotometricStereoResult PhotometricStereo(const Dataset& dataset,
                                          const PhotometricStereoOptions& options);

}  // namespace semfield
