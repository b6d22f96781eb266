#pragma once
// A solid prior for space no view sees (ours; not in SPEC or the reference). Rays end inside
// the solid (occupancy.stop_transmittance), so no loss samples the space behind the visible
// surface: under an overhang, below the substrate, inside a tall particle the field is free to
// turn positive, and the extracted mesh then has cavities carved into the solid (measured on
// the simulated pollen: bench/README.md "Accuracy"). Space behind the coarse surface by a
// margin in every view that images it is solid as far as the data can tell; each step draws
// points uniformly in the box and L_solid = mean over those that are of max(f, 0).
#include <cstdint>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace semfield {

struct TrainingScene;

struct SolidPriorOptions {
  bool enabled = true;
  int points = 8192;    // drawn in the training box per step (only the solid ones are kept)
  double margin = 0.5;  // training units behind the coarse depth (10 % of the box's half-extent)
  int min_views = 2;    // views that must image a point, all of them behind their depth
  double weight = 0.1;  // λ of L_solid

  void Check(std::string_view prefix = {}) const;
};

// Whether x (training coordinates) lies behind the coarse depth by `margin` in every view
// whose image holds it, with at least `min_views` such views and coarse depth on each pixel.
bool BehindEveryView(const TrainingScene& scene, const Eigen::Vector3d& x,
                     const SolidPriorOptions& options);

// The step's drawn points (training coordinates, xyz) that lie behind the coarse depth by
// `margin` in every view that images them (BehindEveryView). Deterministic for a seed.
std::vector<float> DrawSolidPoints(const TrainingScene& scene, const SolidPriorOptions& options,
                                   std::uint64_t seed);

// L_solid = mean of max(f, 0) over the points; adds weight·∂L/∂f to d_sdf.
double SolidPriorLoss(const float* sdf, std::size_t n, double weight, float* d_sdf);

}  // namespace semfield
