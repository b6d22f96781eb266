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

void LearningRateSchedule::Check(std::string_view prefix) const {
  if (total_steps < 1) throw std::logic_error("LearningRateSchedule: total_steps < 1");
  if (warmup_steps < 0 || warmup_steps > 10000000)
    ThrowSettingError(prefix, "warmup_steps", "must be in [0, 10000000]");
  if (!(warmup_start >= 1e-9 && warmup_start <= 1))
    ThrowSettingError(prefix, "warmup_start", "must be in [1e-9, 1]");
  if (!(final_factor >= 1e-9 && final_factor <= 1))
    ThrowSettingError(prefix, "final_factor", "must be in [1e-9, 1]");
}

double CosAnneal::Ratio(int step) const {
  return end_step <= 0 ? 1.0 : std::min(1.0, static_cast<double>(step) / end_step);
}

void CosAnneal::Check(std::string_view prefix) const {
  if (end_step < 0 || end_step > 100000000)
    ThrowSettingError(prefix, "end_step", "must be in [0, 100000000]");
}

void RayBudgetOptions::Check(std::string_view prefix) const {
  constexpr int kMostRays = 1 << 24;
  if (initial_rays < 1 || initial_rays > kMostRays)
    ThrowSettingError(prefix, "initial_rays", "must be in [1, 16777216]");
  if (max_rays < initial_rays || max_rays > kMostRays)
    ThrowSettingError(prefix, "max_rays", "must be in [initial_rays, 16777216]");
  if (target_samples < 1 || target_samples > std::int64_t{1} << 40)
    ThrowSettingError(prefix, "target_samples", "must be in [1, 2^40]");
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

void LossWeights::Check(std::string_view prefix) const {
  auto non_negative = [&](double v, std::string_view name) {
    if (!(v >= 0) || !std::isfinite(v))
      ThrowSettingError(prefix, name, "must be a finite number >= 0");
  };
  non_negative(depth, "depth");
  non_negative(eikonal, "eikonal");
  non_negative(bse, "bse");
  non_negative(reg, "reg");
  non_negative(sparse, "sparse");
  if (!(shadow_alpha >= 1e-9) || !std::isfinite(shadow_alpha))
    ThrowSettingError(prefix, "shadow_alpha", "must be a finite number >= 1e-9");
}

}  // namespace semfield
