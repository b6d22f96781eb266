// The fraction of a BSE segment that a surface hides from a point (SegmentShadowSampler),
// against closed forms and against itself point by point.
#include "semfield/geometry/segment_shadows.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "semfield/core/stage.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/physics/detector.h"

namespace semfield {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

// The camera rotation of the stage tilted about x by `tilt_deg`.
Eigen::Matrix3d TiltedRotation(double tilt_deg) {
  return UntiltedRotation() *
         Eigen::AngleAxisd(tilt_deg * kDegree, Eigen::Vector3d::UnitX()).toRotationMatrix();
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
  AppendBox(wall, {gap, -500, -0.1}, {gap + 2, 500, 500});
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

// A woodpile-like comb: bars on the substrate, every pixel between them partly shadowed.
TriangleMesh Comb() {
  TriangleMesh bars;
  for (int b = 0; b < 6; ++b) AppendBox(bars, {-20, -15 + 5.0 * b, -0.1}, {20, -13 + 5.0 * b, 3});
  return bars;
}

TEST(Shadows, EarlyOutOnlyDropsFaintShadows) {
  const RayCaster scene(Comb(), true);
  const DetectorGeometry detector;
  for (const Eigen::Matrix3d& R : {TiltedRotation(0), TiltedRotation(35)}) {
    const SegmentShadowSampler sampler(detector, R, 64);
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
  const SegmentShadowSampler sampler(detector, TiltedRotation(30), 64);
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
