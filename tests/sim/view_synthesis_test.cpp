// Image synthesis against closed forms: flat planes, a wall's shadow, the noise level.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "semfield/core/stage.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/geometry/segment_shadows.h"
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

// Closed form for a point on the substrate at the foot of a tall, wide wall on its +x side:
// the wall hides the directions with ω_x > 0, so (the cosine weight not depending on the
// azimuth) a segment loses the fraction of its azimuth range with |φ| < 90°.
double HiddenAzimuthFraction(double centre_deg, double width_deg) {
  const int n = 100000;
  int hidden = 0;
  for (int k = 0; k < n; ++k)
    hidden += std::cos((centre_deg + ((k + 0.5) / n - 0.5) * width_deg) * kDegree) > 0;
  return static_cast<double>(hidden) / n;
}

TEST(Shadows, WallHidesTheFacingSegment) {
  const double gap = 0.02;  // µm between the point and the wall
  TriangleMesh wall;
  {
    const Eigen::Vector3d lo(gap, -500, -0.1), hi(gap + 2, 500, 500);
    for (int c = 0; c < 8; ++c)
      wall.vertices.emplace_back(c & 1 ? hi.x() : lo.x(), c & 2 ? hi.y() : lo.y(),
                                 c & 4 ? hi.z() : lo.z());
    wall.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                      {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  }
  const RayCaster scene(wall, true);
  const DetectorGeometry detector;
  const Eigen::Matrix3d R = UntiltedRotation();
  const Eigen::Vector3d p(0, 0, 0), n = Eigen::Vector3d::UnitZ();
  const double width = detector.AzimuthWidthRad() / kDegree;
  const SegmentShadowSampler fine(detector, R, 64 * 64);
  const SegmentShadowSampler standard(detector, R, 64);
  EXPECT_EQ(standard.RaysPerSegment(), 64);
  EXPECT_EQ(fine.RaysPerSegment(), 4096);
  for (int s = 0; s < 4; ++s) {
    const double expected = HiddenAzimuthFraction(detector.segment_azimuths_deg[s], width);
    EXPECT_NEAR(fine.OccludedFraction(scene, s, p, n, 7, 1e-4), expected, 0.01) << "segment " << s;
    double mean = 0;
    for (int trial = 0; trial < 200; ++trial)
      mean += standard.OccludedFraction(scene, s, p, n, 1000 + trial, 1e-4) / 200;
    EXPECT_NEAR(mean, expected, 0.01) << "segment " << s;
  }
  // The segment facing the wall (Q4, 25°) is all but hidden, the opposite one (Q2) untouched.
  EXPECT_GT(fine.OccludedFraction(scene, 3, p, n, 1, 1e-4), 0.99);
  EXPECT_EQ(fine.OccludedFraction(scene, 1, p, n, 1, 1e-4), 0.0);
  // 2 mm away the 0.5 mm wall stays below the segments' lowest elevation (41°).
  EXPECT_EQ(fine.OccludedFraction(scene, 3, {-2000, 0, 0}, n, 1, 1e-4), 0.0);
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

// A woodpile-like comb: bars on the substrate, every pixel between them partly shadowed.
TriangleMesh Comb() {
  TriangleMesh bars;
  for (int b = 0; b < 6; ++b) {
    const Eigen::Vector3d lo(-20, -15 + 5 * b, -0.1), hi(20, -13 + 5 * b, 3);
    const int base = static_cast<int>(bars.vertices.size());
    for (int c = 0; c < 8; ++c)
      bars.vertices.emplace_back(c & 1 ? hi.x() : lo.x(), c & 2 ? hi.y() : lo.y(),
                                 c & 4 ? hi.z() : lo.z());
    for (const Eigen::Vector3i& t : std::vector<Eigen::Vector3i>{{0, 2, 3},
                                                                 {0, 3, 1},
                                                                 {4, 5, 7},
                                                                 {4, 7, 6},
                                                                 {0, 1, 5},
                                                                 {0, 5, 4},
                                                                 {2, 6, 7},
                                                                 {2, 7, 3},
                                                                 {0, 4, 6},
                                                                 {0, 6, 2},
                                                                 {1, 3, 7},
                                                                 {1, 7, 5}})
      bars.triangles.push_back(t + Eigen::Vector3i::Constant(base));
  }
  return bars;
}

TEST(Shadows, EarlyOutOnlyDropsFaintShadows) {
  const RayCaster scene(Comb(), true);
  const DetectorGeometry detector;
  for (const Camera& camera :
       {TiltedCamera(0, TiltAxis::kNone, 1, 1, 1), TiltedCamera(35, TiltAxis::kX, 1, 1, 1)}) {
    const SegmentShadowSampler sampler(detector, camera.R(), 64);
    int dropped = 0, shadowed = 0;
    for (int k = 0; k < 4000; ++k) {
      const Eigen::Vector3d p(-10 + 0.005 * k, -16 + 0.0071 * k, 0);
      for (int s = 0; s < 4; ++s) {
        const double full =
            sampler.OccludedFraction(scene, s, p, Eigen::Vector3d::UnitZ(), k, 1e-4);
        const double fast =
            sampler.OccludedFraction(scene, s, p, Eigen::Vector3d::UnitZ(), k, 1e-4, true);
        shadowed += full > 0;
        if (fast != full) {
          EXPECT_LT(fast, full);  // only mesh occlusion is ever dropped
          EXPECT_LT(full - fast, 0.2);
          ++dropped;
        }
      }
    }
    EXPECT_GT(shadowed, 2000);
    EXPECT_LT(dropped, 0.05 * shadowed);
  }
}

TEST(Shadows, AGroupOfPointsGetsEachPointsOwnFraction) {
  // Tiles of neighbouring points on the comb (on the substrate, on the bars' tops and sides,
  // tilted normals): grouped, every point must get exactly its fraction computed alone.
  const RayCaster scene(Comb(), true);
  const DetectorGeometry detector;
  const SegmentShadowSampler sampler(detector, TiltedCamera(30, TiltAxis::kX, 1, 1, 1).R(), 64);
  int shadowed = 0, compared = 0;
  for (bool early_out : {false, true})
    for (int tile = 0; tile < 60; ++tile) {
      const int size = 1 + tile % SegmentShadowSampler::kMaxGroup;
      std::vector<ShadowPoint> group;
      for (int g = 0; g < size; ++g) {
        const double x = -8 + 0.25 * tile + 0.05 * (g % 4), y = -16 + 0.5 * tile + 0.05 * (g / 4);
        const double z = tile % 3 == 0 ? 3.0 : 0.0;  // some on the bars' level
        const Eigen::Vector3d n =
            Eigen::Vector3d(0.3 * std::sin(g), 0.2 * (tile % 5 - 2), 1).normalized();
        group.push_back({{x, y, z}, n, static_cast<std::uint64_t>(97 * tile + g)});
      }
      for (int s = 0; s < 4; ++s) {
        std::vector<double> fractions(group.size());
        sampler.OccludedFractions(scene, s, group, 1e-4, early_out, fractions);
        for (int g = 0; g < size; ++g) {
          const ShadowPoint& q = group[g];
          EXPECT_EQ(fractions[g], sampler.OccludedFraction(scene, s, q.position, q.normal, q.random,
                                                           1e-4, early_out))
              << "tile " << tile << " point " << g << " segment " << s;
          shadowed += fractions[g] > 0 && fractions[g] < 1;
          ++compared;
        }
      }
    }
  EXPECT_GT(shadowed, compared / 5);  // partial shadows, not only all-or-nothing
  std::vector<ShadowPoint> too_many(SegmentShadowSampler::kMaxGroup + 1);
  std::vector<double> out(too_many.size());
  EXPECT_THROW(sampler.OccludedFractions(scene, 0, too_many, 1e-4, false, out),
               std::invalid_argument);
}

}  // namespace
}  // namespace semfield
