#include "semfield/mesh/extract.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "semfield/mesh/mesh_ops.h"

namespace semfield {
namespace {

constexpr double kPi = std::numbers::pi;

// Sphere of radius r at c, negative inside.
SdfFunction Sphere(Eigen::Vector3d c, double r) {
  return [=](const float* p, std::size_t n, float* f) {
    for (std::size_t i = 0; i < n; ++i)
      f[i] = static_cast<float>((Eigen::Vector3d(p[3 * i], p[3 * i + 1], p[3 * i + 2]) - c).norm() -
                                r);
  };
}

TEST(ExtractSurface, SphereHasItsAreaVolumeAndOutwardOrientation) {
  const SceneBox box{Eigen::Vector3d::Constant(-5), Eigen::Vector3d::Constant(5)};
  ExtractionOptions options;
  options.resolution = 256;
  ExtractionStats stats;
  const TriangleMesh mesh = ExtractSurface(Sphere({0.5, -0.3, 0.2}, 2.0), box, options, &stats);
  ASSERT_FALSE(mesh.Empty());
  EXPECT_NEAR(SurfaceArea(mesh), 4 * kPi * 4, 0.01 * 4 * kPi * 4);
  EXPECT_NEAR(SignedVolume(mesh), 4.0 / 3 * kPi * 8, 0.01 * 4.0 / 3 * kPi * 8);  // > 0: outward
  for (const Eigen::Vector3d& v : mesh.vertices)
    EXPECT_NEAR((v - Eigen::Vector3d(0.5, -0.3, 0.2)).norm(), 2.0, 0.01);
  // The fine box hugs the sphere: the 64³ coarse cells are 0.156 wide, plus 10 %.
  EXPECT_NEAR(stats.fine_box.hi.x(), 2.5 + 0.156 + 0.1 * 4.3, 0.2);
  // Only a shell of blocks is evaluated.
  EXPECT_LT(stats.fine_points, stats.dense_points / 2);
}

TEST(ExtractSurface, SparseEvaluationGivesTheDenseMesh) {
  // A band so wide that every block is evaluated must give the same vertices.
  const SceneBox box{Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(1)};
  ExtractionOptions sparse;
  sparse.resolution = 192;
  ExtractionOptions dense = sparse;
  dense.band = 1000;
  const auto f = Sphere({0.1, 0, 0}, 0.6);
  ExtractionStats s1, s2;
  const TriangleMesh a = ExtractSurface(f, box, sparse, &s1);
  const TriangleMesh b = ExtractSurface(f, box, dense, &s2);
  EXPECT_EQ(s2.fine_points >= s2.dense_points, true);
  EXPECT_LT(s1.fine_points, s2.fine_points);
  ASSERT_GT(a.vertices.size(), 100u);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  EXPECT_NEAR(SurfaceArea(a), SurfaceArea(b), 1e-9 * SurfaceArea(b));
}

TEST(ExtractSurface, NoSignChangeGivesAnEmptyMesh) {
  const SceneBox box{Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(1)};
  EXPECT_TRUE(ExtractSurface(Sphere({0, 0, 0}, 10), box, {}).Empty());
}

// A solid shell (3 > r > 1) has two surfaces: the outside and a bubble within. Keeping the
// component of one outer triangle keeps exactly the outer sphere, with only its vertices.
TEST(KeepComponents, KeepsTheComponentsOfTheGivenTriangles) {
  const SceneBox box{Eigen::Vector3d::Constant(-4), Eigen::Vector3d::Constant(4)};
  ExtractionOptions options;
  options.resolution = 128;
  const SdfFunction shell = [](const float* p, std::size_t n, float* f) {
    for (std::size_t i = 0; i < n; ++i) {
      const float r = Eigen::Vector3f(p[3 * i], p[3 * i + 1], p[3 * i + 2]).norm();
      f[i] = std::max(r - 3.0f, 1.0f - r);
    }
  };
  const TriangleMesh mesh = ExtractSurface(shell, box, options);
  int count = 0;
  const std::vector<int> labels = TriangleComponents(mesh, &count);
  ASSERT_EQ(count, 2);
  int outer = -1;
  for (std::size_t i = 0; i < mesh.triangles.size() && outer < 0; ++i)
    if (mesh.vertices[mesh.triangles[i][0]].norm() > 2) outer = static_cast<int>(i);
  ASSERT_GE(outer, 0);
  const TriangleMesh kept = KeepComponents(mesh, {outer, outer});
  for (const Eigen::Vector3d& v : kept.vertices) ASSERT_NEAR(v.norm(), 3.0, 0.05);
  EXPECT_NEAR(SurfaceArea(kept), 4 * kPi * 9, 0.01 * 4 * kPi * 9);
  EXPECT_NEAR(SurfaceArea(kept) + 4 * kPi, SurfaceArea(mesh), 0.02 * SurfaceArea(mesh));
  std::size_t used = 0;
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) used += labels[i] == labels[outer];
  EXPECT_EQ(kept.triangles.size(), used);
  EXPECT_TRUE(KeepComponents(mesh, {}).Empty());
}

// Keeping marked triangles keeps them in order with only their vertices, and says where each
// kept vertex came from.
TEST(KeepTriangles, KeepsTheMarkedTrianglesAndMapsTheirVertices) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 2, 2}};
  mesh.triangles = {{0, 1, 2}, {1, 3, 2}, {2, 3, 4}};
  std::vector<int> from;
  const TriangleMesh kept = KeepTriangles(mesh, {0, 1, 0}, &from);
  ASSERT_EQ(kept.triangles.size(), 1u);
  EXPECT_EQ(from, (std::vector<int>{1, 3, 2}));
  EXPECT_EQ(kept.triangles[0], Eigen::Vector3i(0, 1, 2));
  for (int k = 0; k < 3; ++k) EXPECT_EQ(kept.vertices[k], mesh.vertices[from[k]]);
  EXPECT_TRUE(KeepTriangles(mesh, {0, 0, 0}).Empty());
  EXPECT_THROW(KeepTriangles(mesh, {1, 1}), std::invalid_argument);
}

}  // namespace
}  // namespace semfield
