#include "semfield/train/schedule.h"

#include <cmath>

#include <gtest/gtest.h>

#include "semfield/core/error.h"

namespace semfield {
namespace {

TEST(LearningRateSchedule, WarmupThenExponentialDecayToTheFinalFactor) {
  const LearningRateSchedule s;  // 3000 steps, 500 warm-up, 0.01 → 1 → 0.1
  EXPECT_DOUBLE_EQ(s.Factor(0), 0.01);
  EXPECT_NEAR(s.Factor(250), 0.505, 1e-12);
  EXPECT_DOUBLE_EQ(s.Factor(500), 1.0);
  EXPECT_NEAR(s.Factor(2999), 0.1, 1e-12);
  // Halfway through the decay: √0.1.
  EXPECT_NEAR(s.Factor(500 + 2499 / 2.0), std::sqrt(0.1), 1e-3);
  for (int step = 501; step < 3000; ++step) EXPECT_LT(s.Factor(step), s.Factor(step - 1));
  LearningRateSchedule bad;
  bad.final_factor = 0;
  EXPECT_THROW(bad.Check(), InputError);
}

TEST(CosAnneal, RampsToOneAtTheEndStep) {
  const CosAnneal a;
  EXPECT_EQ(a.Ratio(0), 0.0);
  EXPECT_DOUBLE_EQ(a.Ratio(3000), 0.15);
  EXPECT_EQ(a.Ratio(40000), 1.0);
}

TEST(RayBudget, ConvergesToTheSampleTarget) {
  RayBudgetOptions spec;  // SPEC §5's target (the default is a quarter of it)
  spec.target_samples = 256 * 1024;
  RayBudget budget(spec);
  EXPECT_EQ(budget.rays(), 256);
  // A scene where every ray takes 64 samples: the fixed point is target / 64 = 4096 rays.
  for (int step = 0; step < 200; ++step)
    budget.Update(static_cast<std::int64_t>(budget.rays()) * 64);
  EXPECT_NEAR(budget.rays(), 4096, 2);
  // 16 samples per ray would need 16384 rays: capped.
  for (int step = 0; step < 200; ++step)
    budget.Update(static_cast<std::int64_t>(budget.rays()) * 16);
  EXPECT_EQ(budget.rays(), 8192);
  budget.Update(0);
  EXPECT_EQ(budget.rays(), 8192);
}

TEST(LossWeights, SpecimenClassDefaults) {
  const LossWeights tpl = LossWeights::For(SpecimenClass::kTPL);
  EXPECT_EQ(tpl.depth, 0.5);
  EXPECT_EQ(tpl.sparse, 0.08);
  EXPECT_EQ(tpl.shadow_alpha, 0.25);
  const LossWeights sic = LossWeights::For(SpecimenClass::kSiC);
  EXPECT_EQ(sic.depth, 0.1);
  EXPECT_EQ(sic.eikonal, 0.1);
  EXPECT_EQ(sic.bse, 1.0);
  EXPECT_EQ(sic.reg, 1.0);
  EXPECT_EQ(sic.sparse, 0.02);
  EXPECT_EQ(sic.shadow_alpha, 0.5);
  EXPECT_EQ(LossWeights::For(SpecimenClass::kPollen).depth, 0.1);
}

}  // namespace
}  // namespace semfield
