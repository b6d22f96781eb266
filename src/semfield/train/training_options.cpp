#include "semfield/train/training_options.h"

#include <cmath>
#include <string>

#include <fmt/format.h>

#include "semfield/core/error.h"

namespace semfield {

LossWeights TrainingOptions::WeightsFor(SpecimenClass specimen) const {
  return weights.value_or(LossWeights::For(specimen));
}

std::map<std::string, std::string> TrainingOptions::StateSettings(const LossWeights& w) const {
  std::map<std::string, std::string> s;
  auto put = [&](std::string_view prefix, std::string_view name, const auto& value) {
    s[std::string(prefix) + std::string(name)] = fmt::format("{}", value);
  };
  put("train.", "seed", seed);
  put("train.", "bse_start_step", bse_start_step);
  put("train.", "shadow_mask_start_step", shadow_mask_start_step);
  put("train.", "shadow_mask", shadow_mask);
  put("train.", "lazy_adam", lazy_adam);
  put("loss.", "depth_mean_over_sampled_rays", depth_mean_over_sampled_rays);
  put("loss.", "depth_confidence", ToString(depth_confidence));
  put("train.", "bse_lr_restart", bse_lr_restart);
  put("loss.", "shadow_mask_signed_d", shadow_mask_signed_d);
  put("train.", "decay_all_groups", decay_all_groups);
  put("scene.", "cube", scene_box.cube);
  put("scene.", "common_view_fraction", scene_box.common_view_fraction);
  put("shadow.", "predict", predicted_shadows.enabled);
  put("shadow.", "grid", predicted_shadows.grid);
  put("shadow.", "rays", predicted_shadows.rays);
  put("shadow.", "max_occluded", predicted_shadows.max_occluded);
  put("shadow.", "dilation", predicted_shadows.dilation);
  put("solid.", "prior", solid_prior.enabled);
  put("solid.", "points", solid_prior.points);
  put("solid.", "margin", solid_prior.margin);
  put("solid.", "min_views", solid_prior.min_views);
  put("solid.", "weight", solid_prior.weight);
  put("train.", "detector_guess", detector_guess);
  put("train.", "gradient_mode", ToString(gradient_mode));
  put("train.", "s_learning_rate", s_learning_rate);
  put("train.", "bse_learning_rate", bse_learning_rate);
  put("train.lr_", "warmup_steps", schedule.warmup_steps);
  put("train.lr_", "warmup_start", schedule.warmup_start);
  put("train.lr_", "final_factor", schedule.final_factor);
  put("loss.", "depth", w.depth);
  put("loss.", "eikonal", w.eikonal);
  put("loss.", "bse", w.bse);
  put("loss.", "reg", w.reg);
  put("loss.", "sparse", w.sparse);
  put("loss.", "shadow_alpha", w.shadow_alpha);
  put("field.", "levels", field.levels);
  put("field.", "features", field.features);
  put("field.", "log2_table_size", field.log2_table_size);
  put("field.", "base_resolution", field.base_resolution);
  put("field.", "per_level_scale", field.per_level_scale);
  put("field.", "hidden", field.hidden);
  put("field.", "activation", ToString(field.activation));
  put("field.", "softplus_beta", field.softplus_beta);
  put("field.", "learning_rate", field.learning_rate);
  put("field.", "weight_decay", field.weight_decay);
  put("field.", "seed", field.seed);
  put("render.", "step", march.step);
  put("render.", "step_pixels", step_pixels);
  put("render.", "stratified", march.stratified);
  put("render.", "initial_rays", rays.initial_rays);
  put("render.", "max_rays", rays.max_rays);
  put("render.", "target_samples", rays.target_samples);
  put("render.anneal_", "end_step", anneal.end_step);
  put("neus.", "initial_variance", initial_variance);
  put("occupancy.", "resolution", occupancy.resolution);
  put("occupancy.", "threshold", occupancy.threshold);
  put("occupancy.", "decay", occupancy.decay);
  put("occupancy.", "update_interval", occupancy.update_interval);
  put("occupancy.", "warmup_steps", occupancy.warmup_steps);
  put("occupancy.", "stop_transmittance", occupancy.stop_transmittance);
  put("scene.", "training_half_extent", training_half_extent);
  put("scene.", "margin", scene_box.margin);
  put("scene.", "lower_quantile", scene_box.lower_quantile);
  put("scene.", "upper_quantile", scene_box.upper_quantile);
  put("scene.", "max_points_per_view", scene_box.max_points_per_view);
  return s;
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
  if (!(initial_variance >= -10 && initial_variance <= 10))
    ThrowSettingError("neus.", "initial_variance", "must be in [-10, 10]");
  if (!(training_half_extent >= 1e-6 && training_half_extent <= 1e6))
    ThrowSettingError("scene.", "training_half_extent", "must be in [1e-6, 1e6]");
  scene_box.Check("scene.");
}

}  // namespace semfield
