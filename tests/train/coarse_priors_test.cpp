// What the trainer draws from the coarse depth alone, against a small simulated pollen grain
// (its tall body shadows the substrate around it and hides the space under it): the predicted
// shadows against the simulator's soft shadows ψ̄, the solid prior's points against the truth.
#include "semfield/train/predicted_shadows.h"
#include "semfield/train/solid_prior.h"

#include <cstdio>

#include <gtest/gtest.h>

#include "semfield/io/dataset.h"
#include "semfield/io/npz.h"
#include "semfield/train/training_views.h"
#include "support/small_pollen.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

class SmallPollen : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    testing::SimulateSmallPollen(dir_->path(),
                                 {{TiltAxis::kNone, 0}, {TiltAxis::kX, 30}, {TiltAxis::kY, -30}});
  }
  static void TearDownTestSuite() { delete dir_; }
  static testing::TempDir* dir_;
};
testing::TempDir* SmallPollen::dir_ = nullptr;

struct Agreement {
  double captured = 0;     // share of Σψ̄ on the pairs predicted shadowed
  double false_alarm = 0;  // share of the pairs without shadow (ψ̄ < 1e−3) predicted shadowed
};

Agreement Compare(const TrainingScene& scene, const std::filesystem::path& root) {
  double psi_all = 0, psi_caught = 0;
  std::int64_t clear = 0, clear_flagged = 0;
  for (const TrainingView& view : scene.views) {
    const NpzArchive truth = ReadNpz(root / "truth" / (ViewFileStem(view.index) + ".npz"));
    const NpyArray& psi = truth.at("shadow_map");
    const std::int64_t K = psi.shape[0], H = psi.shape[1], W = psi.shape[2];
    const float* values = reinterpret_cast<const float*>(psi.data.data());
    for (int s = 0; s < K; ++s)
      for (int r = 0; r < H; ++r)
        for (int c = 0; c < W; ++c) {
          const float v = values[(s * H + r) * W + c];
          if (!std::isfinite(v)) continue;
          const bool flagged = view.predicted_shadow.At(c, r) >> s & 1u;
          psi_all += v;
          if (flagged) psi_caught += v;
          if (v < 1e-3f) {
            ++clear;
            clear_flagged += flagged;
          }
        }
  }
  return {psi_caught / psi_all, static_cast<double>(clear_flagged) / clear};
}

TEST_F(SmallPollen, PredictedShadowsCoverTheSimulatedOnes) {
  Dataset dataset = ReadDataset(dir_->path());
  PredictedShadowOptions options;
  options.grid = 96;  // every pixel
  options.dilation = 0;
  // From the exact depth the prediction is the simulator's rule, short of its ray count and
  // the threshold: nearly all of the shadow, and little else.
  Dataset exact = dataset;
  for (View& view : exact.views) {
    const NpzArchive truth = ReadNpz(dir_->path() / "truth" / (ViewFileStem(view.index) + ".npz"));
    view.depth = ToFloatImage(truth.at("depth_map"), "depth_map");
  }
  TrainingScene scene = PrepareTrainingScene(exact, DatasetSceneBox(dataset), 5.0, false);
  PredictShadows(scene, exact.manifest.segment_azimuths_deg, options);
  const Agreement from_truth = Compare(scene, dir_->path());
  // From the simulated coarse depth (blurred by 1.2 µm, perturbed by 0.5 µm), with the default
  // widening of one grid cell.
  options.dilation = PredictedShadowOptions{}.dilation;
  TrainingScene coarse = PrepareTrainingScene(dataset, DatasetSceneBox(dataset), 5.0, false);
  PredictShadows(coarse, dataset.manifest.segment_azimuths_deg, options);
  const Agreement from_coarse = Compare(coarse, dir_->path());
  std::printf(
      "shadow captured / false alarms: exact depth %.3f / %.3f, coarse depth %.3f / %.3f, "
      "%.1f %% of pairs predicted\n",
      from_truth.captured, from_truth.false_alarm, from_coarse.captured, from_coarse.false_alarm,
      100 * PredictedShadowFraction(coarse, 4));
  EXPECT_GT(from_truth.captured, 0.9);
  EXPECT_LT(from_truth.false_alarm, 0.05);
  EXPECT_GT(from_coarse.captured, 0.8);
  EXPECT_LT(from_coarse.false_alarm, 0.15);
}

// A solid point lies behind the true surface in every view that images it (the prior holds
// for the truth, not only for the coarse depth it is drawn from), and the points fill the
// grain's inside and the space below the substrate.
TEST_F(SmallPollen, SolidPointsLieBehindTheTrueSurface) {
  const Dataset dataset = ReadDataset(dir_->path());
  const TrainingScene scene = PrepareTrainingScene(dataset, DatasetSceneBox(dataset), 5.0, false);
  Dataset exact = dataset;
  for (View& view : exact.views) {
    const NpzArchive truth = ReadNpz(dir_->path() / "truth" / (ViewFileStem(view.index) + ".npz"));
    view.depth = ToFloatImage(truth.at("depth_map"), "depth_map");
  }
  const TrainingScene truth = PrepareTrainingScene(exact, scene.scene_box, 5.0, false);
  SolidPriorOptions options;
  options.points = 20000;
  const std::vector<float> points = DrawSolidPoints(scene, options, 7);
  SolidPriorOptions touching = options;
  touching.margin = 0;  // behind the true surface at all
  int wrong = 0, in_grain = 0;
  const int n = static_cast<int>(points.size() / 3);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d x(points[3 * k], points[3 * k + 1], points[3 * k + 2]);
    if (!BehindEveryView(truth, x, touching)) ++wrong;
    if (scene.frame.ToScene(x).z() > 2.0) ++in_grain;
  }
  std::printf(
      "%d of %d drawn points solid; %d in the grain above z = 2 µm, %d not behind the "
      "true surface\n",
      n, options.points, in_grain, wrong);
  EXPECT_GT(n, options.points / 20);
  EXPECT_GT(in_grain, n / 10);
  EXPECT_LT(wrong, n / 50);
}

TEST(SolidPriorLoss, IsTheMeanPositivePartWithItsGradient) {
  const float sdf[4] = {0.5f, -0.2f, 0.1f, 0.0f};
  float d[4] = {1, 1, 1, 1};
  EXPECT_NEAR(SolidPriorLoss(sdf, 4, 2.0, d), (0.5 + 0.1) / 4, 1e-7);
  EXPECT_FLOAT_EQ(d[0], 1 + 2.0 / 4);
  EXPECT_FLOAT_EQ(d[1], 1);
  EXPECT_FLOAT_EQ(d[2], 1 + 2.0 / 4);
  EXPECT_FLOAT_EQ(d[3], 1);
}

TEST(PredictedShadowOptions, NamesTheSettingItRejects) {
  PredictedShadowOptions o;
  o.max_occluded = 1.0;
  try {
    o.Check("shadow.");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("shadow.max_occluded"), std::string::npos);
  }
}

}  // namespace
}  // namespace semfield
