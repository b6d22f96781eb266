#include "semfield/train/reconstruction_options.h"

#include <cmath>
#include <string>

#include "semfield/core/error.h"

namespace semfield {

std::string_view ToString(GradientMode mode) {
  switch (mode) {
    case GradientMode::kFull:
      return "full";
    case GradientMode::kSimplified:
      return "simplified";
    case GradientMode::kSingleView:
      return "single-view";
  }
  throw std::logic_error("unknown GradientMode");
}

GradientMode ParseGradientMode(std::string_view text) {
  for (GradientMode m : {GradientMode::kFull, GradientMode::kSimplified, GradientMode::kSingleView})
    if (text == ToString(m)) return m;
  throw InputError("unknown gradient mode '" + std::string(text) +
                   "' (valid: full, simplified, single-view)");
}

void ReconstructionOptions::Check() const {
  if (steps < 1) ThrowSettingError("train.steps", "must be at least 1");
  field.Check();
  march.Check();
  occupancy.Check();
  rays.Check();
  LearningRateSchedule s = schedule;
  s.total_steps = steps;
  s.Check();
  if (weights) weights->Check();
  if (bse_start_step < 0) ThrowSettingError("train.bse_start_step", "must not be negative");
  if (shadow_mask_start_step < 0)
    ThrowSettingError("train.shadow_mask_start_step", "must not be negative");
  if (!std::isfinite(initial_variance))
    ThrowSettingError("neus.initial_variance", "must be finite");
  if (!(s_learning_rate >= 0)) ThrowSettingError("train.s_learning_rate", "must not be negative");
  if (!(bse_learning_rate >= 0))
    ThrowSettingError("train.bse_learning_rate", "must not be negative");
  if (!(training_half_extent > 0))
    ThrowSettingError("scene.training_half_extent", "must be positive");
  scene_box.Check();
}

}  // namespace semfield
