#include "semfield/core/stage.h"

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "semfield/core/error.h"

namespace semfield {

void StagePlanOptions::Check(std::string_view prefix) const {
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(tilt_min_deg) || !finite(tilt_max_deg) || tilt_min_deg > tilt_max_deg)
    ThrowSettingError(prefix, "tilt_min_deg", "must be finite and not above tilt_max_deg");
  if (tilt_min_deg < -90 || tilt_max_deg > 90)
    ThrowSettingError(prefix, "tilt_max_deg", "tilts must lie within [-90, 90] degrees");
  if (!finite(tilt_step_deg) || !(tilt_step_deg > 0))
    ThrowSettingError(prefix, "tilt_step_deg", "must be positive");
  if (!rotation_centre.allFinite()) ThrowSettingError(prefix, "rotation_centre", "must be finite");
  if (!finite(distance) || !(distance > 0))
    ThrowSettingError(prefix, "distance", "must be positive");
}

Eigen::Matrix3d UntiltedRotation() { return Eigen::Vector3d(1, -1, -1).asDiagonal(); }

Eigen::Matrix3d SingleAxisStageRotation(double tilt_deg, double rotation_deg) {
  const double deg = std::numbers::pi / 180;
  return UntiltedRotation() *
         Eigen::AngleAxisd(tilt_deg * deg, Eigen::Vector3d::UnitX()).toRotationMatrix() *
         Eigen::AngleAxisd(rotation_deg * deg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

std::vector<StagePose> PlanStagePoses(const StagePlanOptions& options) {
  options.Check("stage.");
  // Count steps from tilt_min so that rounding never drops the last tilt.
  const int steps = static_cast<int>(
      std::floor((options.tilt_max_deg - options.tilt_min_deg) / options.tilt_step_deg + 1e-9));
  std::vector<StagePose> poses;
  for (TiltAxis axis : {TiltAxis::kX, TiltAxis::kY}) {
    const Eigen::Vector3d rotation_axis =
        axis == TiltAxis::kX ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    for (int k = 0; k <= steps; ++k) {
      const double tilt = options.tilt_min_deg + k * options.tilt_step_deg;
      const bool untilted = std::abs(tilt) < 1e-9;
      if (untilted && axis == TiltAxis::kY) continue;
      StagePose pose;
      pose.view = static_cast<int>(poses.size()) + 1;
      pose.axis = untilted ? TiltAxis::kNone : axis;
      pose.tilt_deg = untilted ? 0.0 : tilt;
      if (options.single_axis && axis == TiltAxis::kY && !untilted) {
        pose.rotation_deg = 90;
        pose.R = SingleAxisStageRotation(pose.tilt_deg, pose.rotation_deg);
      } else {
        pose.R = UntiltedRotation() *
                 Eigen::AngleAxisd(pose.tilt_deg * std::numbers::pi / 180.0, rotation_axis)
                     .toRotationMatrix();
      }
      pose.t = -pose.R * options.rotation_centre + Eigen::Vector3d(0, 0, options.distance);
      poses.push_back(pose);
    }
  }
  return poses;
}

}  // namespace semfield
