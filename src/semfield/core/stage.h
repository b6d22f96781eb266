#pragma once
// The stage-tilt series of SPEC §1: the stage tilts about two orthogonal horizontal axes,
// each from −45° to +45° in 5° steps, sharing the untilted view (19 + 19 − 1 = 37 views).
// The compucentric stage keeps the rotation centre fixed in the image, so each view is a
// camera orbiting the centre.
//
// World frame: the substrate is the plane z = const with +z pointing up, towards the
// column. The untilted camera looks straight down: its x axis is world +x, its y axis
// world −y and its z axis (the beam) world −z, i.e. R₀ = diag(1, −1, −1).
// Tilting the stage by angle a about world axis A rotates the specimen by Rₐ about the
// rotation centre c; in the specimen's frame the camera is then R = R₀·Rₐ,
// t = −R·c + (0, 0, distance).
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "semfield/core/enum_names.h"

namespace semfield {

enum class TiltAxis { kNone, kX, kY };
template <>
struct EnumNames<TiltAxis> {
  static constexpr std::string_view kWhat = "tilt axis";
  static constexpr EnumName<TiltAxis> kNames[] = {
      {TiltAxis::kNone, "none"}, {TiltAxis::kX, "x"}, {TiltAxis::kY, "y"}};
};

struct StagePlanOptions {
  double tilt_min_deg = -45.0;                                // degrees
  double tilt_max_deg = 45.0;                                 // degrees
  double tilt_step_deg = 5.0;                                 // degrees
  Eigen::Vector3d rotation_centre = Eigen::Vector3d::Zero();  // scene units
  // Distance from the camera origin (pinhole centre, or the ray-origin plane of an
  // orthographic camera) to the rotation centre along the beam, in scene units.
  double distance = 100.0;
  // The second series as a stage with one tilt axis takes it: rotated by 90° about its
  // normal, then tilted about x (R = R₀·R_x(tilt)·R_z(90°); the image turns with the
  // specimen), instead of tilted about y.
  bool single_axis = false;

  void Check(std::string_view prefix = {}) const;  // throws InputError naming the bad setting
};

struct StagePose {
  int view = 0;  // 1-based, the NNN of camera/NNN.npz
  TiltAxis axis = TiltAxis::kNone;
  double tilt_deg = 0.0;
  double rotation_deg = 0.0;  // stage rotation before the tilt (single-axis stage)
  Eigen::Matrix3d R;          // world-to-camera
  Eigen::Vector3d t;
};

// Views 1…n: the tilts about x from tilt_min to tilt_max (the untilted view among them,
// axis kNone), then the tilts about y with the untilted one left out.
std::vector<StagePose> PlanStagePoses(const StagePlanOptions& options);

// World-to-camera rotation of the untilted view, diag(1, −1, −1).
Eigen::Matrix3d UntiltedRotation();

// The camera of a stage with one tilt axis (world x) that also rotates about its normal:
// R = R₀·R_x(tilt)·R_z(rotation), degrees.
Eigen::Matrix3d SingleAxisStageRotation(double tilt_deg, double rotation_deg);

}  // namespace semfield
