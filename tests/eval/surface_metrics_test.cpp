#include "semfield/eval/surface_metrics.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "semfield/eval/visibility.h"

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

// The substrate z = 0 over [−2, 2]² as a grid of 0.05 cells, without the cells whose centre
// lies within `hole` of the origin.
TriangleMesh GridPlane(double hole = 0) {
  TriangleMesh m;
  const int n = 80;
  const double h = 4.0 / n;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) m.vertices.emplace_back(-2 + j * h, -2 + i * h, 0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (Eigen::Vector2d(-2 + (j + 0.5) * h, -2 + (i + 0.5) * h).norm() < hole) continue;
      const int a = i * (n + 1) + j;
      m.triangles.emplace_back(a, a + 1, a + n + 2);
      m.triangles.emplace_back(a, a + n + 2, a + n + 1);
    }
  return m;
}

// A unit sphere resting on the substrate at the origin, the whole truth of a simulated scene.
TriangleMesh SphereOnSubstrate() {
  return Joined(Sphere(1.0, Eigen::Vector3d(0, 0, 1)), GridPlane());
}

// Looking straight down at the origin from +z: 100 × 100 px of 0.04 over [−2, 2]².
Camera TopView(Projection projection) {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  const double f = projection == Projection::kPinhole ? 25.0 * 10 : 25.0;  // 4 units at depth 10
  K(0, 0) = K(1, 1) = f;
  K(0, 2) = K(1, 2) = 50;
  return Camera(projection, K, Eigen::Vector3d(1, -1, -1).asDiagonal(), Eigen::Vector3d(0, 0, 10),
                100, 100);
}

TEST(SeenByViews, TopViewSeesTheUpperHemisphereAndTheSubstrateAroundIt) {
  for (const Projection projection : {Projection::kOrthographic, Projection::kPinhole}) {
    SCOPED_TRACE(ToString(projection));
    const SeenByViews seen(SphereOnSubstrate(), {TopView(projection)});
    EXPECT_TRUE(seen(Eigen::Vector3d(0, 0, 2)));       // the top of the sphere
    EXPECT_TRUE(seen(Eigen::Vector3d(0.6, 0, 1.8)));   // on it, off axis
    EXPECT_FALSE(seen(Eigen::Vector3d(0.6, 0, 0.2)));  // its lower half
    EXPECT_FALSE(seen(Eigen::Vector3d(0.3, 0.2, 0)));  // the substrate under it
    EXPECT_TRUE(seen(Eigen::Vector3d(1.5, 0.2, 0)));   // the substrate beside it
    EXPECT_FALSE(seen(Eigen::Vector3d(2.5, 0, 0)));    // outside the image
  }
}

TEST(SurfaceMetrics, TruthThatNoViewSeesIsNotMissing) {
  // A reconstruction of exactly what the top view sees: the upper hemisphere and the
  // substrate around the sphere. Against the whole truth, the lower hemisphere and the
  // substrate under it count as missing; against the truth the view sees, nothing does.
  TriangleMesh upper = Sphere(1.0, Eigen::Vector3d(0, 0, 1));
  std::erase_if(upper.triangles, [&](const Eigen::Vector3i& t) {
    return upper.vertices[t[0]].z() + upper.vertices[t[1]].z() + upper.vertices[t[2]].z() < 3;
  });
  const TriangleMesh reconstruction = Joined(upper, GridPlane(1.0));
  SurfaceMetricOptions options;
  options.samples = 40000;
  const auto all = CompareSurfaces(reconstruction, SphereOnSubstrate(), options);
  EXPECT_GT(all.completeness, 0.05);
  options.truth_views = {TopView(Projection::kOrthographic)};
  const auto seen = CompareSurfaces(reconstruction, SphereOnSubstrate(), options);
  EXPECT_LT(seen.completeness, 0.01);
  EXPECT_LT(seen.accuracy, 0.01);
  EXPECT_GT(seen.recall, 0.999);
  EXPECT_LT(seen.normal_error_median_deg, 1.0);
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

// A reconstruction that is the truth plus a sheet 1 unit below the substrate's level (what a
// prior builds in space no view sees): the supported part alone scores as the truth does,
// the sheet's accuracy is its distance, and the areas are the parts' own.
TEST(SupportSplit, ScoresTheSupportedPartAsAMeshOfItsOwn) {
  const TriangleMesh truth = SphereOnSubstrate();
  TriangleMesh sheet = Plane(0.5, 0);
  for (Eigen::Vector3d& v : sheet.vertices) v += Eigen::Vector3d(1.3, 1.3, 1.0);
  const TriangleMesh reconstruction = Joined(truth, sheet);
  std::vector<std::uint8_t> supported(reconstruction.triangles.size(), 1);
  supported[supported.size() - 1] = supported[supported.size() - 2] = 0;
  SurfaceMetricOptions options;
  options.samples = 50000;
  options.region = SceneBox{Eigen::Vector3d(-2, -2, -0.5), Eigen::Vector3d(2, 2, 2.5)};
  const SupportSplit split = CompareSupportedSurfaces(reconstruction, supported, truth, options);
  ASSERT_TRUE(split.supported);
  const SurfaceMetrics self = CompareSurfaces(truth, truth, options);  // the sampling's spacing
  EXPECT_NEAR(split.supported->chamfer, self.chamfer, 0.1 * self.chamfer);
  EXPECT_GT(split.supported->fscore, 0.99);
  const SurfaceMetrics whole = CompareSurfaces(reconstruction, truth, options);
  EXPECT_GT(whole.accuracy, 2 * split.supported->accuracy);
  ASSERT_TRUE(split.unsupported_accuracy);
  // A point (x, y, 1) of the sheet lies min(1, √(x² + y²) − 1) from the truth (the substrate
  // or the sphere): 0.8026 on average over [0.8, 1.8]² (a 2000² grid of that expression).
  EXPECT_NEAR(*split.unsupported_accuracy, 0.8026, 0.01);
  EXPECT_NEAR(split.unsupported_area, 1.0, 1e-9);
  EXPECT_NEAR(split.supported_area, 16 + 4 * std::numbers::pi, 0.05);
  // All supported: no unsupported part to score.
  const SupportSplit all = CompareSupportedSurfaces(
      truth, std::vector<std::uint8_t>(truth.triangles.size(), 1), truth, options);
  EXPECT_FALSE(all.unsupported_accuracy);
  EXPECT_EQ(all.unsupported_area, 0);
}

}  // namespace
}  // namespace semfield
