#include "semfield/train/schedule.h"

#include <algorithm>
#include <cmath>

#include "semfield/core/error.h"

namespace semfield {

double LearningRateSchedule::Factor(int step) const {
  if (step < warmup_steps) return warmup_start + (1.0 - warmup_start) * step / warmup_steps;
  const int decay_steps = total_steps - 1 - warmup_steps;
  if (decay_steps <= 0) return 1.0;
  const double progress = std::min(1.0, static_cast<double>(step - warmup_steps) / decay_steps);
  return std::pow(final_factor, progress);
}

void LearningRateSchedule::Check() const {
  if (total_steps < 1) ThrowSettingError("train.steps", "must be at least 1");
  if (warmup_steps < 0) ThrowSettingError("train.lr_warmup_steps", "must not be negative");
  if (!(warmup_start > 0 && warmup_start <= 1))
    ThrowSettingError("train.lr_warmup_start", "must be in (0, 1]");
  if (!(final_factor > 0 && final_factor <= 1))
    ThrowSettingError("train.lr_final_factor", "must be in (0, 1]");
}

double CosAnneal::Ratio(int step) const {
  return anneal_end <= 0 ? 1.0 : std::min(1.0, static_cast<double>(step) / anneal_end);
}

void RayBudgetOptions::Check() const {
  if (initial_rays < 1) ThrowSettingError("render.initial_rays", "must be at least 1");
  if (max_rays < initial_rays)
    ThrowSettingError("render.max_rays", "must be at least initial_rays");
  if (target_samples < 1) ThrowSettingError("render.target_samples", "must be at least 1");
}

RayBudget::RayBudget(const RayBudgetOptions& options)
    : options_(options), rays_(options.initial_rays) {
  options.Check();
}

void RayBudget::Update(std::int64_t samples_used) {
  // No sample at all (every ray missed the occupied cells): grow as fast as allowed.
  const double ratio = samples_used > 0
                           ? static_cast<double>(options_.target_samples) / samples_used
                           : static_cast<double>(options_.max_rays) / std::max(rays_, 1.0);
  rays_ =
      std::clamp(0.9 * rays_ + 0.1 * rays_ * ratio, 1.0, static_cast<double>(options_.max_rays));
}

LossWeights LossWeights::For(SpecimenClass specimen) {
  LossWeights w;
  if (specimen == SpecimenClass::kPollen || specimen == SpecimenClass::kSiC) {
    w.depth = 0.1;
    w.sparse = 0.02;
    w.shadow_alpha = 0.5;
  }
  return w;
}

void LossWeights::Check() const {
  auto non_negative = [](double v, const char* key) {
    if (!(v >= 0) || !std::isfinite(v)) ThrowSettingError(key, "must be a finite number >= 0");
  };
  non_negative(depth, "loss.depth");
  non_negative(eikonal, "loss.eikonal");
  non_negative(bse, "loss.bse");
  non_negative(reg, "loss.reg");
  non_negative(sparse, "loss.sparse");
  if (!(shadow_alpha > 0) || !std::isfinite(shadow_alpha))
    ThrowSettingError("loss.shadow_alpha", "must be positive");
}

}  // namespace semfield
