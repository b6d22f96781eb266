#include "semfield/core/stage.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "semfield/core/camera.h"
#include "semfield/core/error.h"

namespace semfield {
namespace {

double Degrees(double radians) { return radians * 180.0 / std::numbers::pi; }

TEST(StagePoses, ThirtySevenViewsWithTheRequestedTilts) {
  const std::vector<StagePose> poses = PlanStagePoses({});
  ASSERT_EQ(poses.size(), 37u);
  int untilted = 0, about_x = 0, about_y = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    const StagePose& pose = poses[i];
    EXPECT_EQ(pose.view, static_cast<int>(i) + 1);
    untilted += pose.axis == TiltAxis::kNone;
    about_x += pose.axis == TiltAxis::kX;
    about_y += pose.axis == TiltAxis::kY;
    // The beam's world direction makes the tilt angle with straight down.
    const Eigen::Vector3d beam = pose.R.row(2).transpose();
    EXPECT_NEAR(Degrees(std::acos(std::clamp(-beam.z(), -1.0, 1.0))), std::abs(pose.tilt_deg),
                1e-9);
    // The beam stays perpendicular to the tilt axis.
    if (pose.axis == TiltAxis::kX) {
      EXPECT_NEAR(beam.x(), 0.0, 1e-12);
    }
    if (pose.axis == TiltAxis::kY) {
      EXPECT_NEAR(beam.y(), 0.0, 1e-12);
    }
    EXPECT_NEAR((pose.R * pose.R.transpose() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  }
  EXPECT_EQ(untilted, 1);
  EXPECT_EQ(about_x, 18);
  EXPECT_EQ(about_y, 18);
  EXPECT_DOUBLE_EQ(poses.front().tilt_deg, -45.0);
  EXPECT_DOUBLE_EQ(poses[9].tilt_deg, 0.0);
  EXPECT_DOUBLE_EQ(poses.back().tilt_deg, 45.0);
}

TEST(StagePoses, RotationCentreProjectsToImageCentre) {
  StagePlanOptions options;
  options.rotation_centre = Eigen::Vector3d(3.0, -2.0, 0.5);
  options.distance = 50;
  for (const StagePose& pose : PlanStagePoses(options)) {
    for (Projection projection : {Projection::kOrthographic, Projection::kPinhole}) {
      const Eigen::Matrix3d K =
          projection == Projection::kPinhole
              ? (Eigen::Matrix3d() << 5000, 0, 320, 0, 5000, 240, 0, 0, 1).finished()
              : OrthographicIntrinsics(0.02, 640, 480);
      const Camera camera(projection, K, pose.R, pose.t, 640, 480);
      const Eigen::Vector3d p = camera.Project(options.rotation_centre);
      EXPECT_NEAR(p.x(), 320, 1e-9);
      EXPECT_NEAR(p.y(), 240, 1e-9);
      EXPECT_NEAR(p.z(), 50, 1e-9);
    }
  }
}

TEST(StagePoses, UntiltedCameraLooksDownWithImageYAlongMinusWorldY) {
  const StagePose pose = PlanStagePoses({})[9];
  EXPECT_TRUE(pose.R.isApprox(UntiltedRotation()));
  // A point at +x appears to the right; a point at +y appears higher (smaller v).
  const Camera camera(Projection::kOrthographic, OrthographicIntrinsics(1, 10, 10), pose.R, pose.t,
                      10, 10);
  EXPECT_GT(camera.Project({1, 0, 0}).x(), 5);
  EXPECT_LT(camera.Project({0, 1, 0}).y(), 5);
}

TEST(StagePoses, CustomRangeAndBadSettings) {
  StagePlanOptions options;
  options.tilt_min_deg = -10;
  options.tilt_max_deg = 10;
  options.tilt_step_deg = 10;
  EXPECT_EQ(PlanStagePoses(options).size(), 5u);
  options.tilt_step_deg = 0;
  EXPECT_THROW(PlanStagePoses(options), InputError);
  options.tilt_step_deg = 5;
  options.tilt_min_deg = 20;
  EXPECT_THROW(PlanStagePoses(options), InputError);
}

}  // namespace
}  // namespace semfield
