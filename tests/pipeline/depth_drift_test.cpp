// DepthLossWatch: the depth loss against its value before the BSE term, over windows, and a
// resumed run's history read back to the same drift.
#include "semfield/pipeline/depth_drift.h"

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "semfield/pipeline/reconstruction_outputs.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

// The single-axis tubes' run (the log): 0.014 at step 1000, rising ~linearly to 0.178
// at step 2500 while the BSE loss falls from 0.02 to 0.008; noise on every step, and a wild
// batch now and then.
double TubesDepth(int step) {
  const double noise = 0.002 * std::sin(step * 12.9898);
  const double wild = step % 97 == 0 ? 0.5 : 0.0;
  if (step < 1000) return 0.014 + noise + wild;
  return 0.014 + (0.178 - 0.014) * (step - 1000) / 1500.0 + noise + wild;
}
double TubesBse(int step) { return step < 1000 ? 0 : 0.02 - 0.012 * (step - 1000) / 2000.0; }

TEST(DepthLossWatch, ADepthLossThatDoublesOnceTheBseTermSettledInIsDiverging) {
  DepthLossWatch watch(1000);
  std::optional<DepthLossDrift> first_seen;
  for (int step = 0; step < 3000; ++step) {
    watch.Add(step, TubesDepth(step), TubesBse(step));
    if (step < 1299) EXPECT_FALSE(watch.Drift()) << step;  // three windows with the BSE term
    const auto drift = watch.Drift();
    if (drift && drift->Diverging() && !first_seen) first_seen = drift;
  }
  ASSERT_TRUE(first_seen);
  // Settled at 0.014 + 0.164 · 149.5/1500 = 0.0303 (steps 1100–1199); twice that is reached at
  // step 1000 + 1500 · (0.0606 − 0.014)/0.164 = 1426, the last window's median 50 steps later.
  EXPECT_NEAR(first_seen->step, 1476, 3);
  const DepthLossDrift end = *watch.Drift();
  EXPECT_EQ(end.before_step, 999);
  EXPECT_EQ(end.settled_step, 1199);
  EXPECT_EQ(end.step, 2999);
  EXPECT_NEAR(end.before, 0.014, 0.002);  // the wild batches do not move the medians
  EXPECT_NEAR(end.settled, 0.014 + 0.164 * 149.5 / 1500, 0.002);
  EXPECT_NEAR(end.now, 0.014 + 0.164 * (2949.5 - 1000) / 1500, 0.003);
  EXPECT_NEAR(end.bse_entered, TubesBse(1050), 1e-4);
  EXPECT_NEAR(end.bse_now, TubesBse(2950), 1e-4);
  EXPECT_TRUE(end.Diverging());
  EXPECT_NE(end.Describe().find("at step 1199"), std::string::npos) << end.Describe();
}

// The demo's run (terrace, 256 × 192): the depth loss steps up fourfold as the BSE term
// enters and then stays: the surface left the coarse depth's noise, it did not run away.
TEST(DepthLossWatch, TheStepAsTheBseTermEntersIsNotDivergence) {
  DepthLossWatch watch(1000);
  for (int step = 0; step < 3000; ++step) {
    const double depth =
        step < 1000 ? 0.0056 : 0.022 + 0.0023 * std::min(1.0, (step - 1100) / 1000.0);
    watch.Add(step, depth, step < 1000 ? 0 : 0.012);
  }
  ASSERT_TRUE(watch.Drift());
  EXPECT_GT(watch.Drift()->now, 4 * watch.Drift()->before);
  EXPECT_FALSE(watch.Drift()->Diverging()) << watch.Drift()->Describe();
}

TEST(DepthLossWatch, ASettledRunIsNot) {
  DepthLossWatch watch(1000);
  for (int step = 0; step < 3000; ++step)
    watch.Add(step, 0.02 * std::exp(-step / 800.0) + 0.01, step < 1000 ? 0 : 0.01);
  ASSERT_TRUE(watch.Drift());
  EXPECT_FALSE(watch.Drift()->Diverging());
  EXPECT_LT(watch.Drift()->now, watch.Drift()->settled);
  // NaN losses (a step without depth targets) are no evidence either way.
  watch.Add(3000, NAN, 0.01);
  EXPECT_EQ(watch.Drift()->step, 2999);
}

TEST(DepthLossWatch, AResumedRunReadsTheEarlierStepsBack) {
  testing::TempDir dir;
  DepthLossWatch straight(1000);
  {
    LossHistory history(dir / "loss_history.csv", 0);
    for (int step = 0; step < 1800; ++step) {
      StepStats s;
      s.step = step;
      s.depth = TubesDepth(step);
      s.bse = TubesBse(step);
      history.Append(s);
      straight.Add(step, s.depth, s.bse);
    }
    history.Flush();
  }
  DepthLossWatch resumed(1000);
  resumed.AddHistory(ReadLossHistory(dir / "loss_history.csv"));
  ASSERT_TRUE(straight.Drift() && resumed.Drift());
  EXPECT_EQ(resumed.Drift()->step, straight.Drift()->step);
  EXPECT_NEAR(resumed.Drift()->settled, straight.Drift()->settled, 1e-5);  // CSV precision
  EXPECT_NEAR(resumed.Drift()->now, straight.Drift()->now, 1e-5);
}

}  // namespace
}  // namespace semfield
