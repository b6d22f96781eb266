// Which vertices of a surface the views support (ComputeSurfaceSupport), against closed
// forms: a sphere under one view, and ground hidden under a floating slab from a tilt series.
#include "semfield/geometry/surface_support.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "semfield/core/stage.h"

namespace semfield {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

// A latitude-longitude sphere of radius r about the origin, outward-oriented.
TriangleMesh Sphere(double r, int rings, int segments) {
  TriangleMesh mesh;
  mesh.vertices.emplace_back(0, 0, r);
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double polar = std::numbers::pi * i / rings,
                   azimuth = 2 * std::numbers::pi * j / segments;
      mesh.vertices.emplace_back(r * std::sin(polar) * std::cos(azimuth),
                                 r * std::sin(polar) * std::sin(azimuth), r * std::cos(polar));
    }
  mesh.vertices.emplace_back(0, 0, -r);
  const int south = static_cast<int>(mesh.vertices.size()) - 1;
  auto at = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) {
    mesh.triangles.emplace_back(0, at(1, j), at(1, j + 1));
    mesh.triangles.emplace_back(south, at(rings - 1, j + 1), at(rings - 1, j));
    for (int i = 1; i + 1 < rings; ++i) {
      mesh.triangles.emplace_back(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      mesh.triangles.emplace_back(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  }
  return mesh;
}

// Orthographic views of 200 × 200 px of 0.5 µm about the origin, as the stage plan poses them.
std::vector<Camera> Views(const StagePlanOptions& plan) {
  std::vector<Camera> cameras;
  for (const StagePose& pose : PlanStagePoses(plan))
    cameras.emplace_back(Projection::kOrthographic, OrthographicIntrinsics(0.5, 200, 200), pose.R,
                         pose.t, 200, 200);
  return cameras;
}

StagePlanOptions Untilted() {
  StagePlanOptions plan;
  plan.tilt_min_deg = plan.tilt_max_deg = 0;
  return plan;
}

// Seen from straight above, a vertex's incidence is its polar angle: the cap within 60° is
// supported (a quarter of the sphere's area, (1 − cos 60°)/2), the rest is not, and the lower
// half is seen by no view at all.
TEST(SurfaceSupport, ASphereFromAboveIsSupportedOnItsCapWithinTheBseRange) {
  const TriangleMesh sphere = Sphere(20, 90, 180);
  const std::vector<Camera> views = Views(Untilted());
  ASSERT_EQ(views.size(), 1u);
  const SurfaceSupport support = ComputeSurfaceSupport(sphere, views);
  ASSERT_EQ(support.views.size(), sphere.vertices.size());
  int checked = 0;
  for (std::size_t i = 0; i < sphere.vertices.size(); ++i) {
    const double polar = std::acos(std::clamp(sphere.vertices[i].z() / 20, -1.0, 1.0)) / kDegree;
    if (polar < 89) {
      EXPECT_NEAR(support.incidence_deg[i], polar, 0.5) << i;
      if (std::abs(polar - 60) > 0.5) EXPECT_EQ(support.views[i], polar < 60 ? 1 : 0) << polar;
      ++checked;
    } else if (polar > 91) {
      EXPECT_EQ(support.incidence_deg[i], -1.0f) << polar;
      EXPECT_EQ(support.views[i], 0);
    }
    EXPECT_EQ(support.supported[i], support.views[i] >= 1);
    EXPECT_EQ(support.best_view[i], support.incidence_deg[i] >= 0 ? 0 : -1);
  }
  EXPECT_GT(checked, 5000);
  const double area = support.supported_area + support.unsupported_area;
  EXPECT_NEAR(area, 4 * std::numbers::pi * 400, 0.01 * area);
  EXPECT_NEAR(support.supported_area / area, 0.25, 0.01);
  // A narrower range supports a smaller cap: (1 − cos 30°)/2 of the area.
  const SurfaceSupport narrow = ComputeSurfaceSupport(sphere, views, {.max_incidence_deg = 30});
  EXPECT_NEAR(narrow.supported_area / area, (1 - std::cos(30 * kDegree)) / 2, 0.01);
}

// A 20 µm slab floating 8 µm above the ground, seen by the paper's two tilt series (±45°):
// the ground right under its middle is hidden from every view (a ray leaving it at 45° rises
// 8 µm within 8 µm, still under the slab) and the slab's underside faces away from all of
// them; ground far from the slab is seen by all 37 views at most 45° off its normal.
TEST(SurfaceSupport, GroundUnderAnOverhangIsNotSupported) {
  TriangleMesh mesh;
  const int n = 81;  // ground: z = 0, −40 … 40 µm, 1 µm apart
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) mesh.vertices.emplace_back(i - 40.0, j - 40.0, 0);
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      const int a = i * n + j;
      mesh.triangles.emplace_back(a, a + n, a + n + 1);
      mesh.triangles.emplace_back(a, a + n + 1, a + 1);
    }
  const int base = static_cast<int>(mesh.vertices.size());
  AppendBox(mesh, {-10, -10, 8}, {10, 10, 10});
  const std::vector<Camera> views = Views(StagePlanOptions{});
  ASSERT_EQ(views.size(), 37u);
  const SurfaceSupport support = ComputeSurfaceSupport(mesh, views);
  auto ground = [&](int x, int y) { return (x + 40) * n + (y + 40); };
  EXPECT_EQ(support.views[ground(0, 0)], 0);
  EXPECT_EQ(support.incidence_deg[ground(0, 0)], -1.0f);
  EXPECT_FALSE(support.supported[ground(0, 0)]);
  for (const auto& [x, y] : {std::pair{30, 30}, {-35, 0}, {0, 35}}) {
    EXPECT_EQ(support.views[ground(x, y)], 37) << x << ", " << y;
    EXPECT_NEAR(support.incidence_deg[ground(x, y)], 0, 1e-3);
    ASSERT_GE(support.best_view[ground(x, y)], 0);
    EXPECT_TRUE(views[support.best_view[ground(x, y)]].ViewDirection().isApprox(
        Eigen::Vector3d(0, 0, -1), 1e-9));  // the untilted view
  }
  // Beside the slab, only the views that look past its edge: fewer than all, more than none.
  EXPECT_GT(support.views[ground(0, 13)], 0);
  EXPECT_LT(support.views[ground(0, 13)], 37);
  // The slab's top corners face up (their normals tilted by the sides): supported.
  for (int c = 4; c < 8; ++c) EXPECT_TRUE(support.supported[base + c]) << c;
  // Asking for more views than see a point leaves it unsupported.
  const SurfaceSupport strict = ComputeSurfaceSupport(mesh, views, {.min_views = 38});
  EXPECT_EQ(strict.SupportedVertices(), 0u);
  EXPECT_EQ(strict.supported_area, 0);
}

TEST(SurfaceSupport, NonsenseOptionsNameTheirSetting) {
  const TriangleMesh sphere = Sphere(1, 8, 16);
  EXPECT_THROW(ComputeSurfaceSupport(sphere, {}, {.max_incidence_deg = 0}), InputError);
  EXPECT_THROW(ComputeSurfaceSupport(sphere, {}, {.max_incidence_deg = 91}), InputError);
  EXPECT_THROW(ComputeSurfaceSupport(sphere, {}, {.min_views = 0}), InputError);
  // No views: nothing is supported, and every vertex says so.
  const SurfaceSupport none = ComputeSurfaceSupport(sphere, {});
  EXPECT_EQ(none.SupportedVertices(), 0u);
  EXPECT_GT(none.unsupported_area, 0);
}

}  // namespace
}  // namespace semfield
