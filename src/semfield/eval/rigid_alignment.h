#pragma once
// Rigid registration of a result to the truth before scoring (`semfield eval --align`), as
// multi-view benchmarks align a reconstruction made in its own frame: a first guess from the
// two datasets' cameras of the same views, then point-to-plane ICP of the result's surface
// onto the truth's.
#include <cstdint>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "semfield/core/camera.h"
#include "semfield/core/scene_box.h"
#include "semfield/core/triangle_mesh.h"

namespace semfield {

// X_to = rotation · X_from + translation.
struct RigidTransform {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator()(const Eigen::Vector3d& x) const { return rotation * x + translation; }
  double AngleDeg() const;
};

// The transform that takes the frame of `from` onto that of `to`, the same views' cameras in
// the same order and units: R_to·Q = R_from and R_to·w + t_to = t_from per view, Q averaged
// (the rotation nearest the mean) and w by least squares (only the image-plane rows for
// orthographic views, which do not fix the depth). InputError for different view counts.
RigidTransform TransformBetweenCameras(const std::vector<Camera>& from,
                                       const std::vector<Camera>& to);

struct AlignmentOptions {
  int samples = 50000;  // on each surface
  int iterations = 50;
  double trim = 2.5;  // pairs further apart than this × their median distance are left out
  std::uint64_t seed = 0;

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

struct Alignment {
  RigidTransform transform;
  double rms_before = 0, rms_after = 0;  // point-to-plane, of the kept pairs, mesh units
  int iterations = 0;
};

// Point-to-plane ICP of `moving` onto `fixed` (its part inside `region`) from `initial`, with a
// weak pull towards `initial` for what the surfaces leave free (a round specimen's turn).
// InputError if either surface has no samples there.
Alignment AlignSurfaces(const TriangleMesh& moving, const TriangleMesh& fixed,
                        const SceneBox& region, const RigidTransform& initial,
                        const AlignmentOptions& options = {});

}  // namespace semfield
