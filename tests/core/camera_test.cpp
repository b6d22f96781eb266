#include "semfield/core/camera.h"

#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "semfield/core/error.h"

namespace semfield {
namespace {

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

Camera RandomCamera(Projection projection, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Matrix3d R = RandomRotation(rng);
  const Eigen::Vector3d t(u(rng), u(rng), 20 + u(rng));
  Eigen::Matrix3d K;
  if (projection == Projection::kPinhole) {
    K << 4000 + 100 * u(rng), 0.5 * u(rng), 512 + 10 * u(rng), 0, 4100 + 100 * u(rng),
        384 + 10 * u(rng), 0, 0, 1;
  } else {
    K = OrthographicIntrinsics(0.01 * (1.5 + u(rng)), 1024, 768);
  }
  return Camera(projection, K, R, t, 1024, 768);
}

class CameraModels : public ::testing::TestWithParam<Projection> {};

TEST_P(CameraModels, ProjectInvertsBackProject) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uu(0, 1024), vv(0, 768), zz(15, 25);
  for (int trial = 0; trial < 50; ++trial) {
    const Camera camera = RandomCamera(GetParam(), rng);
    for (int k = 0; k < 20; ++k) {
      const double u = uu(rng), v = vv(rng), z = zz(rng);
      const Eigen::Vector3d p = camera.Project(camera.BackProject(u, v, z));
      EXPECT_NEAR(p.x(), u, 1e-7);
      EXPECT_NEAR(p.y(), v, 1e-7);
      EXPECT_NEAR(p.z(), z, 1e-9);
    }
  }
}

TEST_P(CameraModels, PixelRayPassesThroughBackProjectedPointAtRayDistance) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uu(0, 1024), vv(0, 768), zz(15, 25);
  for (int trial = 0; trial < 50; ++trial) {
    const Camera camera = RandomCamera(GetParam(), rng);
    const double u = uu(rng), v = vv(rng), z = zz(rng);
    const Ray ray = camera.PixelRay(u, v);
    EXPECT_NEAR(ray.direction.norm(), 1.0, 1e-12);
    // SPEC §2: ray distance = z-depth · ‖K⁻¹[u v 1]ᵀ‖ (1 for orthographic).
    const double distance = z * camera.RayDistancePerDepth(u, v);
    EXPECT_LT((ray.At(distance) - camera.BackProject(u, v, z)).norm(), 1e-9);
    const Eigen::Vector3d seen = camera.Project(ray.At(distance));
    EXPECT_NEAR(seen.x(), u, 1e-7);
    EXPECT_NEAR(seen.y(), v, 1e-7);
  }
}

INSTANTIATE_TEST_SUITE_P(All, CameraModels,
                         ::testing::Values(Projection::kOrthographic, Projection::kPinhole),
                         [](const auto& info) { return std::string(ToString(info.param)); });

// A pixel's footprint is the pixel size of an orthographic camera at every depth and z/f of a
// pinhole one (the geometric mean of z/fx and z/fy).
TEST(Camera, PixelFootprintIsThePixelSizeOrDepthOverFocalLength) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.2, -0.1, 20);
  const Camera orthographic(Projection::kOrthographic, OrthographicIntrinsics(0.05, 640, 480), R, t,
                            640, 480);
  Eigen::Matrix3d K;
  K << 4000, 0, 320, 0, 4100, 240, 0, 0, 1;
  const Camera pinhole(Projection::kPinhole, K, R, t, 640, 480);
  for (const double z : {15.0, 25.0}) {
    EXPECT_NEAR(orthographic.PixelFootprint(orthographic.BackProject(100, 300, z)), 0.05, 1e-12);
    EXPECT_NEAR(pinhole.PixelFootprint(pinhole.BackProject(100, 300, z)),
                z / std::sqrt(4000.0 * 4100.0), 1e-12);
  }
}

TEST(Camera, PixelCentresAreHalfIntegers) {
  const Eigen::Matrix3d K = OrthographicIntrinsics(0.5, 4, 2);
  const Camera camera(Projection::kOrthographic, K, Eigen::Matrix3d::Identity(),
                      Eigen::Vector3d::Zero(), 4, 2);
  // Principal point (2, 1) is the image centre; pixel (0, 0) centre lies 1.5 px left, 0.5 up.
  const Ray ray = camera.PixelCentreRay(0, 0);
  EXPECT_NEAR(ray.origin.x(), -0.75, 1e-12);
  EXPECT_NEAR(ray.origin.y(), -0.25, 1e-12);
  EXPECT_NEAR(ray.direction.z(), 1.0, 1e-12);
}

TEST(Camera, OrthographicRaysAreParallelToTheViewDirection) {
  std::mt19937 rng(3);
  const Camera camera = RandomCamera(Projection::kOrthographic, rng);
  const Ray a = camera.PixelRay(0, 0), b = camera.PixelRay(1000, 700);
  EXPECT_LT((a.direction - b.direction).norm(), 1e-12);
  EXPECT_LT((a.direction - camera.ViewDirection()).norm(), 1e-12);
}

TEST(Camera, RejectsBadMatrices) {
  const Eigen::Matrix3d K = OrthographicIntrinsics(1, 8, 8);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Matrix3d nan_K = K;
  nan_K(0, 2) = std::nan("");
  EXPECT_THROW(Camera(Projection::kPinhole, nan_K, I, t, 8, 8), InputError);
  Eigen::Matrix3d skew_R = I;
  skew_R(0, 1) = 0.1;
  EXPECT_THROW(Camera(Projection::kPinhole, K, skew_R, t, 8, 8), InputError);
  EXPECT_THROW(Camera(Projection::kPinhole, K, -I, t, 8, 8), InputError);  // reflection
  Eigen::Matrix3d bad_K = K;
  bad_K(2, 2) = 2;
  EXPECT_THROW(Camera(Projection::kPinhole, bad_K, I, t, 8, 8), InputError);
  EXPECT_THROW(Camera(Projection::kPinhole, K, I, t, 0, 8), InputError);
  EXPECT_THROW(ParseEnum<Projection>("perspective"), InputError);
  EXPECT_EQ(ParseEnum<Projection>("pinhole"), Projection::kPinhole);
}

}  // namespace
}  // namespace semfield
