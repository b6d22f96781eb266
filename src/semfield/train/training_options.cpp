#include "semfield/train/training_options.h"

#include <cmath>
#include <string>

#include <fmt/format.h>

#include "semfield/core/error.h"
#include "semfield/train/settings_table.h"

namespace semfield {

LossWeights TrainingOptions::WeightsFor(SpecimenClass specimen) const {
  return weights.value_or(LossWeights::For(specimen));
}

std::map<std::string, std::string> TrainingOptions::StateSettings(const LossWeights& w) const {
  TrainingOptions options = *this;
  LossWeights weights = w;
  SettingsTable table;
  AddTrainingSettings(table, options, weights);
  std::map<std::string, std::string> settings;
  for (const auto& [key, row] : table.rows())
    if (row.in_checkpoint) settings[key] = row.get();
  return settings;
}

// The prefixes are the setting groups of docs/reconstruction.md, under which a user sets these
// fields (train.steps, field.levels, render.step, ...); the ranges live here and nowhere else.
void TrainingOptions::Check() const {
  constexpr int kMostSteps = 10000000;
  if (steps < 1 || steps > kMostSteps)
    ThrowSettingError("train.", "steps", "must be in [1, 10000000]");
  field.Check("field.");
  march.Check("render.");
  if (!(step_pixels >= 0 && step_pixels <= 1000))
    ThrowSettingError("render.", "step_pixels", "must be in [0, 1000]");
  rays.Check("render.");
  anneal.Check("render.anneal_");
  occupancy.Check("occupancy.");
  predicted_shadows.Check("shadow.");
  solid_prior.Check("solid.");
  LearningRateSchedule s = schedule;
  s.total_steps = steps;
  s.Check("train.lr_");
  if (weights) weights->Check("loss.");
  if (bse_start_step < 0 || bse_start_step > kMostSteps)
    ThrowSettingError("train.", "bse_start_step", "must be in [0, 10000000]");
  if (shadow_mask_start_step < 0 || shadow_mask_start_step > kMostSteps)
    ThrowSettingError("train.", "shadow_mask_start_step", "must be in [0, 10000000]");
  if (!(s_learning_rate >= 0 && s_learning_rate <= 1))
    ThrowSettingError("train.", "s_learning_rate", "must be in [0, 1]");
  if (!(bse_learning_rate >= 0 && bse_learning_rate <= 1))
    ThrowSettingError("train.", "bse_learning_rate", "must be in [0, 1]");
  if (!(depth_max_s_times_step >= 0 && depth_max_s_times_step <= 1e6))
    ThrowSettingError("loss.", "depth_max_s_times_step", "must be in [0, 1e6] (0: no bound)");
  if (!(initial_variance >= -10 && initial_variance <= 10))
    ThrowSettingError("neus.", "initial_variance", "must be in [-10, 10]");
  if (!(training_half_extent >= 1e-6 && training_half_extent <= 1e6))
    ThrowSettingError("scene.", "training_half_extent", "must be in [1e-6, 1e6]");
  scene_box.Check("scene.");
}

}  // namespace semfield
