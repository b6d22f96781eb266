#include "semfield/eval/view_metrics.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "semfield/core/stage.h"

namespace semfield {
namespace {

constexpr int kW = 40, kH = 30;
constexpr double kPixel = 0.5;

// A grid mesh of z = scale·h(x, y) under a straight-down orthographic camera, and the truth of
// scale 1 as the simulator writes it (z-depth, world normals).
double H(double x, double y) { return 2 * std::exp(-(x * x + y * y) / 20); }

TriangleMesh Surface(double scale) {
  TriangleMesh mesh;
  const int n = 81;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = -12 + 24.0 * i / (n - 1), y = -12 + 24.0 * j / (n - 1);
      mesh.vertices.emplace_back(x, y, scale * H(x, y));
    }
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i;
      mesh.triangles.emplace_back(a, a + 1, a + n + 1);
      mesh.triangles.emplace_back(a, a + n + 1, a + n);
    }
  return mesh;
}

TEST(ViewMetrics, ASurfaceAgainstItselfAndAgainstItsStretchedCopy) {
  const Camera camera(Projection::kOrthographic, OrthographicIntrinsics(kPixel, kW, kH),
                      UntiltedRotation(), Eigen::Vector3d(0, 0, 50), kW, kH);
  FloatImage depth(kH, kW);
  std::array<FloatImage, 3> normal{FloatImage(kH, kW), FloatImage(kH, kW), FloatImage(kH, kW)};
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c) {
      const Eigen::Vector3d p = camera.BackProject(c + 0.5, r + 0.5, 50);
      const double e = 1e-5;
      const double hx = (H(p.x() + e, p.y()) - H(p.x() - e, p.y())) / (2 * e);
      const double hy = (H(p.x(), p.y() + e) - H(p.x(), p.y() - e)) / (2 * e);
      const Eigen::Vector3d n = Eigen::Vector3d(-hx, -hy, 1).normalized();
      depth(r, c) = static_cast<float>(50 - H(p.x(), p.y()));
      for (int k = 0; k < 3; ++k) normal[k](r, c) = static_cast<float>(n[k]);
    }
  depth(0, 0) = std::numeric_limits<float>::quiet_NaN();  // the truth sees nothing there
  const ViewSurfaceMetrics same = CompareInView(Surface(1), camera, depth, normal);
  EXPECT_EQ(same.pixels, kW * kH - 1);
  EXPECT_LT(same.normal_error_median_deg, 0.5);  // the grid's facets
  EXPECT_LT(same.height_rms, 0.01);
  EXPECT_NEAR(same.relief_ratio, 1, 0.01);
  const ViewSurfaceMetrics stretched = CompareInView(Surface(1.5), camera, depth, normal);
  EXPECT_NEAR(stretched.relief_ratio, 1.5, 0.02);
  EXPECT_GT(stretched.normal_error_p90_deg, 3);
  // Only the truth within the range counts.
  const ViewSurfaceMetrics steep = CompareInView(Surface(1), camera, depth, normal, 5);
  EXPECT_LT(steep.pixels, same.pixels);
}

}  // namespace
}  // namespace semfield
