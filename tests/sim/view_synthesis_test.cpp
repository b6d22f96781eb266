// Image synthesis against closed forms: flat planes, a wall's shadow, the noise level.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "semfield/core/stage.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/physics/bse_model.h"
#include "semfield/physics/detector.h"
#include "semfield/sim/view_synthesis.h"

namespace semfield {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

// A square of half-size `half` through `centre` with unit normal `normal`.
TriangleMesh Plane(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal, double half) {
  const Eigen::Vector3d u = normal.unitOrthogonal(), v = normal.cross(u);
  TriangleMesh mesh;
  for (int c = 0; c < 4; ++c)
    mesh.vertices.push_back(centre + (c & 1 ? half : -half) * u + (c & 2 ? half : -half) * v);
  mesh.triangles = {{0, 1, 3}, {0, 3, 2}};
  return mesh;
}

Camera TiltedCamera(double tilt_deg, TiltAxis axis, int width, int height, double pixel) {
  const Eigen::Vector3d a =
      axis == TiltAxis::kY ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  const Eigen::Matrix3d R =
      UntiltedRotation() * Eigen::AngleAxisd(tilt_deg * kDegree, a).toRotationMatrix();
  const Eigen::Vector3d t = Eigen::Vector3d(0, 0, 50);
  return Camera(Projection::kOrthographic, OrthographicIntrinsics(pixel, width, height), R, t,
                width, height);
}

ViewRenderOptions DefaultRender() {
  ViewRenderOptions options;
  options.bse = SimulatedBseParameters(options.detector, {});
  options.se_image = false;
  return options;
}

TEST(RenderView, FlatTiltedPlaneShowsTheForwardModelWithoutShadows) {
  const Eigen::Vector3d normal =
      Eigen::Vector3d(std::sin(25 * kDegree) * std::cos(40 * kDegree),
                      std::sin(25 * kDegree) * std::sin(40 * kDegree), std::cos(25 * kDegree));
  const RayCaster scene(Plane({0, 0, 1}, normal, 100), false);
  const ViewRenderOptions options = DefaultRender();
  const BseForwardModel model(options.detector.segment_azimuths_deg);
  for (const Camera& camera :
       {TiltedCamera(0, TiltAxis::kNone, 48, 32, 0.5), TiltedCamera(-30, TiltAxis::kX, 48, 32, 0.5),
        TiltedCamera(20, TiltAxis::kY, 48, 32, 0.5)}) {
    const ViewTruth truth = RenderView(scene, camera, 1, options);
    for (int s = 0; s < 4; ++s) {
      const double F = model.Evaluate(options.bse, s, normal, camera.R());
      double mean_error = 0;
      for (int r = 0; r < 32; ++r)
        for (int c = 0; c < 48; ++c) {
          ASSERT_TRUE(std::isfinite(truth.depth(r, c)));
          EXPECT_NEAR(truth.shadow_free[s](r, c), F, 1e-6);
          EXPECT_EQ(truth.occluded[s](r, c), 0.0f);
          EXPECT_EQ(truth.shadow[s](r, c), 0.0f);
          // 5.5 σ of the noise plus half a grey level of rounding.
          const double error = truth.segments[s](r, c) - 255 * F;
          EXPECT_LE(std::abs(error), 5.5 * 0.9142 + 0.5);
          mean_error += error / (32 * 48);
        }
      EXPECT_NEAR(mean_error, 0.0, 0.15);  // unbiased: 6 σ/√N
    }
    EXPECT_NEAR(Eigen::Vector3d(truth.normal_x(5, 5), truth.normal_y(5, 5), truth.normal_z(5, 5))
                    .dot(normal),
                1.0, 1e-6);
  }
}

TEST(RenderView, SurfaceTiltedTowardASegmentIsBrightestInIt) {
  // Normal leaning toward world +x = image right in the untilted view: the segment nearest
  // azimuth 0° (Q4 at 25°) is brightest, the one at 205° (Q2) darkest.
  const Eigen::Vector3d normal = Eigen::Vector3d(std::sin(30 * kDegree), 0, std::cos(30 * kDegree));
  const RayCaster scene(Plane({0, 0, 1}, normal, 100), false);
  const ViewTruth truth =
      RenderView(scene, TiltedCamera(0, TiltAxis::kNone, 8, 8, 0.5), 1, DefaultRender());
  EXPECT_GT(truth.shadow_free[3](4, 4), truth.shadow_free[0](4, 4));
  EXPECT_GT(truth.shadow_free[3](4, 4), truth.shadow_free[2](4, 4));
  EXPECT_LT(truth.shadow_free[1](4, 4), truth.shadow_free[0](4, 4));
  EXPECT_LT(truth.shadow_free[1](4, 4), truth.shadow_free[2](4, 4));
}

TEST(RenderView, NoiseOnAFlatRegionMatchesTheSpecifiedSigma) {
  const RayCaster scene(TriangleMesh{}, true);  // the bare substrate
  const ViewRenderOptions options = DefaultRender();
  const ViewTruth truth =
      RenderView(scene, TiltedCamera(0, TiltAxis::kNone, 200, 150, 0.5), 3, options);
  const double expected = std::sqrt(0.9142 * 0.9142 + 1.0 / 12);  // grey levels
  for (int s = 0; s < 4; ++s) {
    double sum = 0, sum2 = 0;
    const int n = 200 * 150;
    for (std::uint8_t v : truth.segments[s].reshaped()) {
      sum += v;
      sum2 += double(v) * v;
    }
    const double mean = sum / n;
    const double sigma = std::sqrt((sum2 - n * mean * mean) / (n - 1));
    EXPECT_NEAR(sigma / expected, 1.0, 0.05) << "segment " << s;
    EXPECT_EQ(truth.occluded[s].maxCoeff(), 0.0f);
  }
}

TEST(RenderView, SameSeedSameImages) {
  const Eigen::Vector3d normal = Eigen::Vector3d(0.2, 0.1, 1).normalized();
  const RayCaster scene(Plane({0, 0, 1}, normal, 100), true);
  ViewRenderOptions options = DefaultRender();
  options.se_image = true;
  const Camera camera = TiltedCamera(10, TiltAxis::kX, 32, 24, 0.5);
  const ViewTruth a = RenderView(scene, camera, 2, options);
  const ViewTruth b = RenderView(scene, camera, 2, options);
  for (int s = 0; s < 4; ++s) EXPECT_EQ(a.segments[s], b.segments[s]);
  EXPECT_EQ(*a.se, *b.se);
  options.seed = 2;
  const ViewTruth c = RenderView(scene, camera, 2, options);
  EXPECT_NE(a.segments[0], c.segments[0]);
}

}  // namespace
}  // namespace semfield
