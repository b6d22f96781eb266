#include "semfield/eval/surface_metrics.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace semfield {
namespace {

// UV sphere of radius r at c, outward triangles.
TriangleMesh Sphere(double r, const Eigen::Vector3d& c, int n = 200) {
  TriangleMesh m;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      const double th = std::numbers::pi * i / n, ph = std::numbers::pi * j / n;
      m.vertices.push_back(c + r * Eigen::Vector3d(std::sin(th) * std::cos(ph),
                                                   std::sin(th) * std::sin(ph), std::cos(th)));
    }
  auto id = [&](int i, int j) { return i * 2 * n + (j % (2 * n)); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      m.triangles.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.triangles.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  return m;
}

// A square of side s in the plane z = 0, rotated by `angle` about x.
TriangleMesh Plane(double s, double angle) {
  TriangleMesh m;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()).toRotationMatrix();
  for (const auto& v : {Eigen::Vector3d(-s, -s, 0), Eigen::Vector3d(s, -s, 0),
                        Eigen::Vector3d(s, s, 0), Eigen::Vector3d(-s, s, 0)})
    m.vertices.push_back(R * v);
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

const SceneBox kBig{Eigen::Vector3d::Constant(-10), Eigen::Vector3d::Constant(10)};

TEST(SurfaceMetrics, ConcentricSpheresGiveTheRadiusGap) {
  SurfaceMetricOptions options;
  options.samples = 50000;
  options.region = kBig;
  const auto m = CompareSurfaces(Sphere(2.1, Eigen::Vector3d::Zero()),
                                 Sphere(2.0, Eigen::Vector3d::Zero()), options);
  EXPECT_NEAR(m.accuracy, 0.1, 0.005);
  EXPECT_NEAR(m.completeness, 0.1, 0.005);
  EXPECT_NEAR(m.chamfer, 0.1, 0.005);
  EXPECT_LT(m.normal_error_mean_deg, 1.5);  // radial normals agree
}

TEST(SurfaceMetrics, MeshAgainstItselfIsZeroUpToSampling) {
  SurfaceMetricOptions options;
  options.samples = 50000;
  options.region = kBig;
  const TriangleMesh s = Sphere(1.0, Eigen::Vector3d(0.3, 0, 0));
  const auto m = CompareSurfaces(s, s, options);
  // Independent samples of the same surface: the mean gap shrinks as 1/√(density).
  EXPECT_LT(m.chamfer, 0.01);
  EXPECT_NEAR(m.fscore, 1.0, 1e-9);
}

TEST(SurfaceMetrics, RotatedPlaneGivesTheRotationAngle) {
  SurfaceMetricOptions options;
  options.samples = 20000;
  options.region = SceneBox{Eigen::Vector3d(-0.5, -0.5, -1), Eigen::Vector3d(0.5, 0.5, 1)};
  const auto m =
      CompareSurfaces(Plane(1.0, 10.0 * std::numbers::pi / 180), Plane(1.0, 0.0), options);
  EXPECT_NEAR(m.normal_error_mean_deg, 10.0, 1e-6);
  EXPECT_NEAR(m.normal_error_median_deg, 10.0, 1e-6);
}

TEST(SurfaceMetrics, RegionOfInterestLeavesTheSubstrateOut) {
  TriangleMesh truth = Sphere(1.0, Eigen::Vector3d(0, 0, 1.0));
  const std::size_t base = truth.vertices.size();
  for (const auto& v : {Eigen::Vector3d(-20, -20, 0), Eigen::Vector3d(20, -20, 0),
                        Eigen::Vector3d(20, 20, 0), Eigen::Vector3d(-20, 20, 0)})
    truth.vertices.push_back(v);
  const int b = static_cast<int>(base);
  truth.triangles.emplace_back(b, b + 1, b + 2);
  truth.triangles.emplace_back(b, b + 2, b + 3);
  const SceneBox roi = RegionOfInterest(truth);
  EXPECT_NEAR(roi.lo.z(), -0.2, 1e-9);  // 10 % of the height below the substrate
  EXPECT_NEAR(roi.hi.x(), 1.2, 1e-3);
  // Only the substrate near the sphere's foot counts: a reconstruction of the sphere and the
  // substrate 0.05 higher is 0.05 off wherever it is.
  TriangleMesh reconstruction = Sphere(1.05, Eigen::Vector3d(0, 0, 1.0));
  for (int k = 0; k < 4; ++k)
    reconstruction.vertices.push_back(truth.vertices[base + k] + Eigen::Vector3d(0, 0, 0.05));
  const int rb = static_cast<int>(reconstruction.vertices.size()) - 4;
  reconstruction.triangles.emplace_back(rb, rb + 1, rb + 2);
  reconstruction.triangles.emplace_back(rb, rb + 2, rb + 3);
  SurfaceMetricOptions options;
  options.samples = 40000;
  const auto m = CompareSurfaces(reconstruction, truth, options);
  EXPECT_NEAR(m.chamfer, 0.05, 0.008);
}

}  // namespace
}  // namespace semfield
