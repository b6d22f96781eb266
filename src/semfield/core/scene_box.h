#pragma once
// The scene box of SPEC §3 (all sampling happens inside it) and the training frame, in
// which the box's largest half-extent is 5 units, as in the reference's [−5, 5]³ field box.
#include <optional>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "semfield/core/camera.h"
#include "semfield/core/image.h"

namespace semfield {

struct SceneBox {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(-1.0);
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(1.0);

  Eigen::Vector3d Centre() const { return 0.5 * (lo + hi); }
  Eigen::Vector3d HalfExtent() const { return 0.5 * (hi - lo); }
  // The cube about the same centre whose every half-extent is the largest one.
  SceneBox Cube() const {
    const Eigen::Vector3d h = Eigen::Vector3d::Constant(HalfExtent().maxCoeff());
    return {Centre() - h, Centre() + h};
  }
  bool Contains(const Eigen::Vector3d& p) const {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
  // Maps the box to the unit cube [0, 1]³ (the hash encoding's domain).
  Eigen::Vector3d ToUnit(const Eigen::Vector3d& p) const {
    return ((p - lo).array() / (hi - lo).array()).matrix();
  }
  // Parameter interval [t0, t1] of the ray inside the box, t0 ≥ t_min; nullopt if missed.
  std::optional<std::pair<double, double>> Intersect(const Ray& ray, double t_min = 0.0) const;

  void Check() const;  // throws InputError: non-finite or empty box
};

struct SceneBoxOptions {
  // Robust bounds: per-axis quantiles of the back-projected coarse-depth points, so that a
  // few outliers of the coarse geometry do not inflate the box.
  double lower_quantile = 0.002;
  double upper_quantile = 0.998;
  double margin = 0.1;              // added on each side, as a fraction of the box's largest extent
  int max_points_per_view = 50000;  // depth pixels sampled per view (evenly strided)
  // Only points inside the images of at least this fraction of the views are bounded: the
  // substrate that only the tilted views reach at their edges would otherwise set the box
  // (several times the specimen's width on the simulated particles), and with it the training
  // units, so that the march step and the hash grid's cells are coarser on the specimen
  // (measured: bench/README.md "Accuracy"). 0 bounds every point (SPEC §3 as written).
  double common_view_fraction = 0.9;
  // The reference's fixed cube instead: every axis as long as the largest, about the same
  // centre (the hash grid then has cubic cells; the fitted box maps each axis to [0, 1]).
  bool cube = false;

  void Check(std::string_view prefix = {}) const;
};

// Robust box of world points (SPEC §3), with the margin. Throws InputError if empty.
SceneBox SceneBoxFromPoints(std::vector<Eigen::Vector3d> points, const SceneBoxOptions& options);

// Back-projects the valid (finite, positive) z-depth pixels of every view and bounds them.
struct DepthView {
  const Camera* camera;
  const FloatImage* z_depth;
};
SceneBox SceneBoxFromDepth(std::span<const DepthView> views, const SceneBoxOptions& options);

// Similarity from scene coordinates to training coordinates (SPEC §3):
// x_train = (x_scene − centre)·scale, with scale = half_extent / largest half-extent of the box.
struct TrainingFrame {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double scale = 1.0;  // training units per scene unit

  static TrainingFrame For(const SceneBox& box, double half_extent = 5.0);
  Eigen::Vector3d ToTraining(const Eigen::Vector3d& p) const { return (p - centre) * scale; }
  Eigen::Vector3d ToScene(const Eigen::Vector3d& p) const { return p / scale + centre; }
  SceneBox ToTraining(const SceneBox& box) const {
    return {ToTraining(box.lo), ToTraining(box.hi)};
  }
};

}  // namespace semfield
