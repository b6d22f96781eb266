#include "semfield/coarse/features.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "semfield/acquisition/import.h"
#include "textured_scene.h"

namespace semfield {
namespace {

// Two orthographic views of a stage tilted about the image x axis see every point at the same
// u: the affine epipolar constraint is u' − u = 0, i.e. (a, b, c, d, e) ∝ (1, 0, −1, 0, 0);
// after a drift (Δu, Δv) of the second, e = −Δu/√2.
TEST(Features, AffineFundamentalOfATiltAboutX) {
  const Camera a = StageCamera(Projection::kOrthographic, 0, 0, 0.5, 200, 150, 0);
  const Camera b = StageCamera(Projection::kOrthographic, 12, 0, 0.5, 200, 150, 0);
  std::mt19937 random(3);
  std::uniform_real_distribution<double> u(-30, 30);
  std::vector<Eigen::Vector2d> first, second;
  const Eigen::Vector2d drift(3.5, -7);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d X(u(random), u(random), 0.3 * u(random));
    first.push_back(a.Project(X).head<2>());
    second.push_back(b.Project(X).head<2>() + drift);
  }
  Eigen::Matrix<double, 5, 1> f = FitAffineFundamental(first, second);
  if (f[0] < 0) f = -f;
  const double s = 1 / std::sqrt(2.0);
  EXPECT_NEAR(f[0], s, 1e-9);
  EXPECT_NEAR(f[1], 0, 1e-9);
  EXPECT_NEAR(f[2], -s, 1e-9);
  EXPECT_NEAR(f[3], 0, 1e-9);
  EXPECT_NEAR(f[4], -drift.x() * s, 1e-7);
  // A match moved across its epipolar line by 2 px is 2 px from it.
  EXPECT_NEAR(AffineEpipolarDistance(f, first[0], second[0]), 0, 1e-9);
  EXPECT_NEAR(AffineEpipolarDistance(f, first[0], second[0] + Eigen::Vector2d(2, 0)), 2, 1e-9);
  EXPECT_NEAR(AffineEpipolarDistance(f, first[0], second[0] + Eigen::Vector2d(0, 5)), 0, 1e-9);
}

// Rays of exact observations meet at the point, orthographic and pinhole.
TEST(Features, TriangulationIsExact) {
  for (const Projection projection : {Projection::kOrthographic, Projection::kPinhole}) {
    Dataset dataset;
    for (const double tilt : {-10.0, 0.0, 15.0})
      dataset.views.push_back(
          View{static_cast<int>(dataset.views.size()) + 1,
               StageCamera(projection, tilt, tilt > 0 ? 90 : 0, 0.1, 320, 240, 500),
               {},
               {},
               {},
               std::nullopt});
    const Eigen::Vector3d X(1.5, -2.25, 3.0);
    Track track;
    for (int v = 0; v < 3; ++v)
      track.observations.push_back({v, dataset.views[v].camera.Project(X).head<2>()});
    track.point = TriangulateTrack(dataset, track);
    EXPECT_LT((track.point - X).norm(), 1e-9) << ToString(projection);
    EXPECT_LT(TrackReprojectionError(dataset, track), 1e-9);
  }
}

// SIFT tracks of a textured hemisphere, verified by the epipolar geometry, triangulate onto
// its surface.
TEST(Features, TracksOfATexturedSceneLieOnItsSurface) {
  const testing::TexturedScene scene =
      testing::MakeTexturedScene(Projection::kOrthographic, 192, 144, {-10, -5, 0, 5, 10}, 35);
  const FeatureTracks result = MatchFeatureTracks(scene.dataset, FeatureOptions{});
  ASSERT_GT(result.tracks.size(), 200u);
  int on_surface = 0, multi_view = 0, kept = 0;
  for (const Track& t : result.tracks) {
    if (TrackReprojectionError(scene.dataset, t) > 3) continue;  // as coarse geometry keeps them
    ++kept;
    const Eigen::Vector3d& p = t.point;
    const double distance =
        p.head<2>().norm() < scene.radius ? std::abs(p.norm() - scene.radius) : std::abs(p.z());
    // Two views 5° apart place a point to 0.5 px / sin 5° ≈ 6 px along the beam.
    on_surface += distance < 3;
    multi_view += t.observations.size() >= 3;
  }
  EXPECT_GT(kept, 0.9 * result.tracks.size());
  EXPECT_GT(on_surface, 0.98 * kept);
  EXPECT_GT(multi_view, 0.3 * kept);
  // The untilted view (the third) links the two series.
  bool linked = false;
  for (const MatchedPair& p : result.pairs) linked |= p.a == 2 && p.b >= 5 && p.inliers > 0;
  EXPECT_TRUE(linked);
}

}  // namespace
}  // namespace semfield
