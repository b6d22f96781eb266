#include "semfield/field/adam.h"

#include <cmath>

#include <gtest/gtest.h>

#include "semfield/core/error.h"

namespace semfield {
namespace {

// PyTorch's AdamW, in double: decay, moments, bias-corrected step.
struct ReferenceAdamW {
  double p, m = 0, v = 0;
  void Step(double g, int t, double lr, double wd) {
    p *= 1 - lr * wd;
    m = 0.9 * m + 0.1 * g;
    v = 0.99 * v + 0.01 * g * g;
    const double bias1 = 1 - std::pow(0.9, t), bias2 = 1 - std::pow(0.99, t);
    p -= lr / bias1 * m / (std::sqrt(v) / std::sqrt(bias2) + 1e-15);
  }
};

TEST(AdamW, DenseGroupFollowsTheAdamWUpdate) {
  ParameterStore store;
  const ParameterGroupId id = store.AddGroup("w", 3, {0.01, 0.01, 0});
  const float init[3] = {1.0f, -2.0f, 0.5f};
  for (int i = 0; i < 3; ++i) store.values(id)[i] = init[i];
  ReferenceAdamW ref[3] = {{init[0]}, {init[1]}, {init[2]}};
  AdamW adam;
  for (int t = 1; t <= 5; ++t) {
    for (int i = 0; i < 3; ++i) store.gradients(id)[i] = static_cast<float>(0.3 * i - 0.2 * t);
    adam.Step(store, 0.5);
    for (int i = 0; i < 3; ++i) ref[i].Step(0.3 * i - 0.2 * t, t, 0.005, 0.01);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(store.gradients(id)[i], 0.0f);  // consumed
  }
  EXPECT_EQ(adam.step_count(), 5);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(store.values(id)[i], ref[i].p, 1e-6);
}

// Lazy rows: untouched rows keep value and moments; touched rows get the dense update with
// the global step count in the bias correction.
TEST(AdamW, LazyGroupUpdatesTouchedRowsOnly) {
  ParameterStore store;
  const ParameterGroupId id = store.AddGroup("table", 8, {0.01, 0.01, 2});
  for (int i = 0; i < 8; ++i) store.values(id)[i] = 1.0f + i;
  ReferenceAdamW ref[8];
  for (int i = 0; i < 8; ++i) ref[i].p = 1.0 + i;
  AdamW adam;
  // Step 1 touches rows 1 and 3; step 2 touches row 3 only.
  for (int t = 1; t <= 2; ++t) {
    for (int row : {1, 3}) {
      if (t == 2 && row == 1) continue;
      store.touched_rows(id)[row] = 1;
      for (int k = 0; k < 2; ++k) {
        const double g = 0.5 - 0.25 * k + 0.1 * t;
        store.gradients(id)[2 * row + k] = static_cast<float>(g);
        ref[2 * row + k].Step(g, t, 0.01, 0.01);
      }
    }
    adam.Step(store);
    // The step consumed the gradients: zero, and no row left flagged.
    for (int i = 0; i < 8; ++i) EXPECT_EQ(store.gradients(id)[i], 0.0f);
    for (int row = 0; row < 4; ++row) EXPECT_EQ(store.touched_rows(id)[row], 0);
  }
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(store.values(id)[i], ref[i].p, 1e-6) << i;
  // Rows 0 and 2 were never touched: no weight decay, no moments.
  for (int i : {0, 1, 4, 5}) {
    EXPECT_EQ(store.values(id)[i], 1.0f + i);
    EXPECT_EQ(adam.first_moment()[i], 0.0f);
    EXPECT_EQ(adam.second_moment()[i], 0.0f);
  }
  // Row 1's moments were left as step 1 made them.
  EXPECT_NEAR(adam.first_moment()[2], 0.1 * 0.6, 1e-7);
}

// Dense (lazy_rows = false): every row steps, so an untouched row still decays, as on the
// reference's GPU optimiser; touched rows get the same update as in lazy mode.
TEST(AdamW, DenseModeUpdatesEveryRow) {
  ParameterStore store;
  const ParameterGroupId id = store.AddGroup("table", 4, {0.01, 0.01, 2});
  for (int i = 0; i < 4; ++i) store.values(id)[i] = 1.0f + i;
  ReferenceAdamW ref[4];
  for (int i = 0; i < 4; ++i) ref[i].p = 1.0 + i;
  AdamW adam({.lazy_rows = false});
  for (int t = 1; t <= 3; ++t) {
    store.touched_rows(id)[1] = 1;  // row 1 has gradients; row 0 none
    for (int k = 0; k < 2; ++k) store.gradients(id)[2 + k] = static_cast<float>(0.3 - 0.1 * k);
    for (int i = 0; i < 4; ++i) ref[i].Step(i >= 2 ? 0.3 - 0.1 * (i - 2) : 0.0, t, 0.01, 0.01);
    adam.Step(store);
  }
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(store.values(id)[i], ref[i].p, 1e-6) << i;
  EXPECT_NE(store.values(id)[0], 1.0f);  // decayed although never touched
}

TEST(AdamW, OptionsAreChecked) {
  AdamOptions o;
  o.beta2 = 1.0;
  EXPECT_THROW(AdamW{o}, InputError);
  o = {};
  o.epsilon = 0;
  EXPECT_THROW(AdamW{o}, InputError);
}

}  // namespace
}  // namespace semfield
