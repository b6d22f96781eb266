#include "semfield/field/adam.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "semfield/core/error.h"

namespace semfield {
namespace {

struct Update {
  float beta1, beta2, epsilon;
  float step_size;  // lr / (1 − β₁ᵗ)
  float inv_bias2;  // 1 / sqrt(1 − β₂ᵗ)
  float decay;      // 1 − lr·weight_decay

  void Apply(float& p, float& m, float& v, float g) const {
    m = beta1 * m + (1.0f - beta1) * g;
    v = beta2 * v + (1.0f - beta2) * g * g;
    p = p * decay - step_size * m / (std::sqrt(v) * inv_bias2 + epsilon);
  }
};

// Rows [r0, r1) of one block, `width` features each, a row updated unless `lazy` and its
// flag in `touched` (the block's flags) is clear. Every element is computed and the result
// selected (branch-free: a touched row is as likely as not, so a branch would mispredict half
// the time), against a flag per element laid out like the values, so that the loop
// vectorises. kWidth > 0 fixes the width at compile time.
template <int kWidth>
inline void UpdateBlock(const Update& update, bool lazy, const uint8_t* touched, int64_t r0,
                        int64_t r1, float* p, float* m, float* v, float* g, int64_t width) {
  if constexpr (kWidth > 0) {
    alignas(64) int32_t keep[kTouchedBlockRows * kWidth];  // 32-bit, as wide as the values
    const int64_t count = (r1 - r0) * kWidth;
    for (int64_t r = 0; r < r1 - r0; ++r)
      for (int j = 0; j < kWidth; ++j) keep[r * kWidth + j] = !lazy || touched[r] != 0;
    p += r0 * kWidth, m += r0 * kWidth, v += r0 * kWidth, g += r0 * kWidth;
    const Update u = update;  // a copy the stores below cannot alias
    for (int64_t i = 0; i < count; ++i) {
      float pi = p[i], mi = m[i], vi = v[i];
      u.Apply(pi, mi, vi, g[i]);
      p[i] = keep[i] ? pi : p[i];
      m[i] = keep[i] ? mi : m[i];
      v[i] = keep[i] ? vi : v[i];
      g[i] = 0.0f;
    }
  } else {
    for (int64_t r = r0; r < r1; ++r) {
      if (lazy && !touched[r - r0]) {
        std::fill(g + r * width, g + (r + 1) * width, 0.0f);
        continue;
      }
      for (int64_t i = r * width; i < (r + 1) * width; ++i) {
        update.Apply(p[i], m[i], v[i], g[i]);
        g[i] = 0.0f;
      }
    }
  }
}

// The lazy update over blocks of kTouchedBlockRows rows: a block no sample reached is skipped
// after one look at its flags. kWidth > 0 fixes the row width at compile time; 0 takes it
// from `width`.
template <int kWidth>
void LazyStep(const Update& update, bool lazy, int64_t rows, uint8_t* touched, float* p, float* m,
              float* v, float* g, int64_t width = kWidth) {
  const int64_t blocks = (rows + kTouchedBlockRows - 1) / kTouchedBlockRows;
#pragma omp parallel for schedule(static)
  for (int64_t b = 0; b < blocks; ++b) {
    const int64_t r0 = b * kTouchedBlockRows, r1 = std::min(rows, r0 + kTouchedBlockRows);
    if (lazy && !AnyTouched(touched + r0, r1 - r0)) continue;
    UpdateBlock<kWidth>(update, lazy, touched + r0, r0, r1, p, m, v, g, width);
    std::fill(touched + r0, touched + r1, 0);
  }
}

}  // namespace

void AdamOptions::Check(std::string_view prefix) const {
  if (!(beta1 >= 0 && beta1 < 1)) ThrowSettingError(prefix, "beta1", "must lie in [0, 1)");
  if (!(beta2 >= 0 && beta2 < 1)) ThrowSettingError(prefix, "beta2", "must lie in [0, 1)");
  if (!(epsilon > 0) || !std::isfinite(epsilon))
    ThrowSettingError(prefix, "epsilon", "must be finite and positive");
}

AdamW::AdamW(const AdamOptions& options) : options_(options) { options_.Check("adam."); }

void AdamW::SetState(int64_t step, std::vector<float> first_moment,
                     std::vector<float> second_moment) {
  if (step < 0 || first_moment.size() != second_moment.size())
    throw std::logic_error("AdamW::SetState: inconsistent state");
  step_ = step;
  m_ = std::move(first_moment);
  v_ = std::move(second_moment);
}

void AdamW::Step(ParameterStore& store, double lr_factor) {
  if (!(lr_factor >= 0) || !std::isfinite(lr_factor))
    throw std::logic_error("AdamW::Step: learning-rate factor must be finite and >= 0");
  m_.resize(store.size(), 0.0f);
  v_.resize(store.size(), 0.0f);
  ++step_;
  const double bias1 = 1.0 - std::pow(options_.beta1, static_cast<double>(step_));
  const double bias2 = 1.0 - std::pow(options_.beta2, static_cast<double>(step_));
  for (ParameterGroupId id = 0; id < store.group_count(); ++id) {
    const ParameterGroup& group = store.group(id);
    const double lr = lr_factor * group.options.learning_rate;
    const Update update{static_cast<float>(options_.beta1),
                        static_cast<float>(options_.beta2),
                        static_cast<float>(options_.epsilon),
                        static_cast<float>(lr / bias1),
                        static_cast<float>(1.0 / std::sqrt(bias2)),
                        static_cast<float>(1.0 - lr * group.options.weight_decay)};
    float* p = store.values(id).data();
    float* g = store.gradients(id).data();
    float* m = m_.data() + group.offset;
    float* v = v_.data() + group.offset;
    if (!group.options.row_width) {
      for (size_t i = 0; i < group.size; ++i) {
        update.Apply(p[i], m[i], v[i], g[i]);
        g[i] = 0.0f;
      }
      continue;
    }
    const int64_t width = static_cast<int64_t>(group.options.row_width);
    const int64_t rows = static_cast<int64_t>(group.rows());
    uint8_t* touched = store.touched_rows(id).data();
    if (width == 2)
      LazyStep<2>(update, options_.lazy_rows, rows, touched, p, m, v,
                  g);  // the hash grid: 2 features per row
    else
      LazyStep<0>(update, options_.lazy_rows, rows, touched, p, m, v, g, width);
  }
}

}  // namespace semfield
