#pragma once
// The dataset as the trainer sees it: cameras, coarse depth and BSE images in training
// coordinates (SPEC §3), preprocessed once.
#include <vector>

#include "semfield/core/scene_box.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/io/dataset.h"
#include "semfield/train/predicted_shadows.h"
#include "semfield/train/training_options.h"

namespace semfield {

struct TrainingView {
  int index = 0;
  const Camera* camera = nullptr;  // scene coordinates
  FloatImage depth;                // distance along the pixel ray, training units; NaN = none
  FloatImage confidence;
  std::vector<FloatImage> segments;  // SPEC §2: blurred, [0, 1]; empty for depth-only views
  // Single-view gradient mode only: per-pixel world normal targets (3 per pixel, NaN where
  // the ratios are undefined).
  std::vector<float> normal_target;
  // Segments the coarse geometry predicts in shadow (predicted_shadows.h); empty: none.
  PredictedShadowMap predicted_shadow;

  bool HasBse() const { return !segments.empty(); }
};

struct TrainingScene {
  SceneBox scene_box;     // scene units
  TrainingFrame frame;    // scene → training
  SceneBox training_box;  // the scene box in training units
  std::vector<TrainingView> views;
  int width = 0, height = 0;
  // Coarse depth pixels of all views, and those whose point lies outside the scene box
  // (not used as targets).
  std::int64_t depth_targets = 0, depth_outside_box = 0;

  // Ray through pixel (col, row) centre of view v, in training coordinates.
  Ray PixelRay(int view, int col, int row) const;
};

// Median over the views of a pixel's footprint at the scene box's centre
// (Camera::PixelFootprint), scene units; NaN if the centre is behind every pinhole camera.
double PixelFootprint(const Dataset& dataset, const SceneBox& scene_box);

// The march step Δ of a run over `scene_box`, training units: render.step, or
// render.step_pixels pixel footprints where that is shorter.
double MarchStep(const TrainingOptions& options, const Dataset& dataset, const SceneBox& scene_box);
// The same over the dataset's scene box (DatasetSceneBox), computed only if step_pixels asks.
double MarchStep(const TrainingOptions& options, const Dataset& dataset);

// `with_normal_targets`: compute the single-view normal targets (4Q datasets only).
TrainingScene PrepareTrainingScene(const Dataset& dataset, const SceneBox& scene_box,
                                   double half_extent, bool with_normal_targets);

// The single-view difference-over-sum normal of SPEC §6 for one pixel's 4 segment values, in
// the §6 camera frame (x right, y up, z toward the detector), unit length; azimuths in
// degrees of Q1..Q4. Pairs: Q1–Q3 and Q2–Q4; a surface tilted towards a segment brightens it.
Eigen::Vector3d SingleViewCameraNormal(const float values[4],
                                       const std::vector<double>& azimuths_deg);

// The triangles of `surface` (training coordinates) that a ray through every stride-th
// pixel of some view meets first (a triangle once per ray that meets it).
std::vector<int> TrianglesSeen(const TrainingScene& scene, const RayCaster& surface, int stride);

}  // namespace semfield
