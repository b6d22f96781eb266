#include "semfield/field/adam.h"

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

}  // namespace

void AdamOptions::Check() const {
  if (!(beta1 >= 0 && beta1 < 1)) ThrowSettingError("adam.beta1", "must lie in [0, 1)");
  if (!(beta2 >= 0 && beta2 < 1)) ThrowSettingError("adam.beta2", "must lie in [0, 1)");
  if (!(epsilon > 0) || !std::isfinite(epsilon))
    ThrowSettingError("adam.epsilon", "must be finite and positive");
}

AdamW::AdamW(const AdamOptions& options) : options_(options) { options_.Check(); }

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
    const float* g = store.gradients(id).data();
    float* m = m_.data() + group.offset;
    float* v = v_.data() + group.offset;
    if (!group.options.row_width) {
      for (size_t i = 0; i < group.size; ++i) update.Apply(p[i], m[i], v[i], g[i]);
      continue;
    }
    const int64_t width = static_cast<int64_t>(group.options.row_width);
    const int64_t rows = static_cast<int64_t>(group.rows());
    const uint8_t* touched = store.touched_rows(id).data();
#pragma omp parallel for schedule(static)
    for (int64_t r = 0; r < rows; ++r) {
      if (!touched[r]) continue;
      for (int64_t i = r * width; i < (r + 1) * width; ++i) update.Apply(p[i], m[i], v[i], g[i]);
    }
  }
}

}  // namespace semfield
