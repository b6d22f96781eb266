#include "semfield/core/scene_box.h"

#include <random>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "semfield/core/stage.h"

namespace semfield {
namespace {

TEST(SceneBox, RobustBoundsIgnoreOutliers) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 20000; ++i) points.emplace_back(u(rng), 2 * u(rng), 0.5 * u(rng));
  for (int i = 0; i < 10; ++i) points.emplace_back(100, -100, 100);  // stray coarse depth
  SceneBoxOptions options;
  options.margin = 0;
  const SceneBox box = SceneBoxFromPoints(points, options);
  EXPECT_NEAR(box.hi.x(), 1.0, 0.02);
  EXPECT_NEAR(box.lo.y(), -2.0, 0.04);
  EXPECT_NEAR(box.hi.z(), 0.5, 0.01);
  options.margin = 0.1;  // 10 % of the largest extent (4) on each side
  const SceneBox padded = SceneBoxFromPoints(points, options);
  EXPECT_NEAR(padded.hi.x() - box.hi.x(), 0.4, 0.01);
}

TEST(SceneBox, RayIntersection) {
  const SceneBox box{{-1, -1, -1}, {1, 1, 1}};
  auto hit = box.Intersect({{0, 0, -5}, {0, 0, 1}});
  ASSERT_TRUE(hit);
  EXPECT_DOUBLE_EQ(hit->first, 4);
  EXPECT_DOUBLE_EQ(hit->second, 6);
  EXPECT_FALSE(box.Intersect({{2, 0, -5}, {0, 0, 1}}));
  EXPECT_FALSE(box.Intersect({{0, 0, 5}, {0, 0, 1}}));  // box behind the origin
  hit = box.Intersect({{0, 0, 0}, {0, 0, 1}});          // origin inside
  ASSERT_TRUE(hit);
  EXPECT_DOUBLE_EQ(hit->first, 0);
}

TEST(SceneBox, FromDepthOfAPlaneSeenByTheStageViews) {
  // Substrate z = 0, seen by all 37 views; the depth maps are exact z-depths.
  StagePlanOptions stage;
  stage.distance = 10;
  std::vector<Camera> cameras;
  std::vector<FloatImage> depths;
  for (const StagePose& pose : PlanStagePoses(stage)) {
    cameras.emplace_back(Projection::kOrthographic, OrthographicIntrinsics(0.1, 20, 10), pose.R,
                         pose.t, 20, 10);
    FloatImage z(10, 20);
    for (int r = 0; r < 10; ++r) {
      for (int c = 0; c < 20; ++c) {
        const Ray ray = cameras.back().PixelCentreRay(c, r);
        const double s = -ray.origin.z() / ray.direction.z();
        z(r, c) = static_cast<float>(cameras.back().WorldToCamera(ray.At(s)).z());
      }
    }
    z(0, 0) = std::nanf("");  // holes are skipped
    depths.push_back(z);
  }
  std::vector<DepthView> views;
  for (size_t i = 0; i < cameras.size(); ++i) views.push_back({&cameras[i], &depths[i]});
  SceneBoxOptions options;
  options.margin = 0;
  const SceneBox box = SceneBoxFromDepth(views, options);
  EXPECT_NEAR(box.lo.z(), -0.05 * (box.hi - box.lo).maxCoeff() / 2, 1e-3);  // thickened plane
  EXPECT_GT(box.hi.x(), 0.9);
  EXPECT_LT(box.lo.x(), -0.9);
  EXPECT_LT(box.hi.x(), 1.6);  // the 45° views see up to 1/cos 45° ≈ 1.41 along x
}

TEST(SceneBox, TrainingFrameHasHalfExtentFive) {
  const SceneBox box{{10, 20, 30}, {14, 22, 31}};
  const TrainingFrame frame = TrainingFrame::For(box);
  const SceneBox train = frame.ToTraining(box);
  EXPECT_NEAR(train.HalfExtent().maxCoeff(), 5.0, 1e-12);
  EXPECT_LT(train.Centre().norm(), 1e-12);
  const Eigen::Vector3d p(11, 21, 30.5);
  EXPECT_LT((frame.ToScene(frame.ToTraining(p)) - p).norm(), 1e-12);
  // The same box in other units gives the same training coordinates.
  const SceneBox in_mm{box.lo / 1000, box.hi / 1000};
  EXPECT_LT((TrainingFrame::For(in_mm).ToTraining(p / 1000) - frame.ToTraining(p)).norm(), 1e-9);
}

TEST(SceneBox, RejectsEmptyInput) {
  EXPECT_THROW(SceneBoxFromPoints({}, {}), InputError);
  EXPECT_THROW((SceneBox{{0, 0, 0}, {1, 0, 1}}.Check()), InputError);
}

}  // namespace
}  // namespace semfield
