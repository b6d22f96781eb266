#include "semfield/train/settings_table.h"

namespace semfield {

void SettingsTable::Add(std::string key, std::function<void(const std::string&)> set,
                        std::function<std::string()> get, SettingAttributes attributes) {
  SettingRow row{std::move(attributes)};
  row.key = key;
  row.set = std::move(set);
  row.get = std::move(get);
  if (!rows_.emplace(key, std::move(row)).second)
    throw std::logic_error("SettingsTable: the key " + key + " is bound twice");
}

void SettingsTable::Set(const std::string& key, const std::string& value) {
  const auto it = rows_.find(key);
  if (it == rows_.end()) {
    std::string valid;
    for (const auto& [k, row] : rows_) valid += (valid.empty() ? "" : ", ") + k;
    ThrowSettingError(key, "unknown key (valid: preset, " + valid + ")");
  }
  it->second.set(value);
}

const SettingRow* SettingsTable::Find(const std::string& key) const {
  const auto it = rows_.find(key);
  return it == rows_.end() ? nullptr : &it->second;
}

void SettingsTable::Flag(const std::string& key, bool& field, SettingAttributes attributes) {
  Add(
      key,
      [&field, key](const std::string& text) {
        if (text == "true" || text == "1" || text == "on")
          field = true;
        else if (text == "false" || text == "0" || text == "off")
          field = false;
        else
          ThrowSettingError(key, "'" + text + "' is not true or false");
      },
      [&field] { return std::string(field ? "true" : "false"); }, std::move(attributes));
}

// The keys are the prefixes TrainingOptions::Check hands out followed by the field's name, so
// that a range error names the key bound here. Every row but train.steps (which may grow on
// a resume) and field.threads (which changes no result) is part of the training state.
void AddTrainingSettings(SettingsTable& r, TrainingOptions& t, LossWeights& w) {
  const SettingAttributes kNotInCheckpoint{.in_checkpoint = false};
  r.Number("train.steps", t.steps, kNotInCheckpoint);
  r.Number("train.seed", t.seed);
  r.Number("train.bse_start_step", t.bse_start_step);
  r.Number("train.shadow_mask_start_step", t.shadow_mask_start_step);
  r.Flag("train.shadow_mask", t.shadow_mask);
  r.Flag("train.lazy_adam", t.lazy_adam, {.reference = "false"});
  r.Flag("loss.depth_mean_over_sampled_rays", t.depth_mean_over_sampled_rays,
         {.reference = "true"});
  r.Choice("loss.depth_confidence", t.depth_confidence, {.before_recorded = "coarse"});
  r.Number("loss.depth_max_s_times_step", t.depth_max_s_times_step,
           {.before_recorded = "0", .reference = "0"});
  r.Flag("train.bse_lr_restart", t.bse_lr_restart, {.reference = "true"});
  r.Flag("loss.shadow_mask_signed_d", t.shadow_mask_signed_d, {.reference = "true"});
  r.Flag("train.decay_all_groups", t.decay_all_groups, {.reference = "true"});
  r.Flag("scene.cube", t.scene_box.cube, {.reference = "true"});
  r.Number("scene.common_view_fraction", t.scene_box.common_view_fraction, {.reference = "0"});
  r.Number("scene.lower_quantile", t.scene_box.lower_quantile);
  r.Number("scene.upper_quantile", t.scene_box.upper_quantile);
  r.Number("scene.max_points_per_view", t.scene_box.max_points_per_view);
  r.Number("scene.training_half_extent", t.training_half_extent);
  r.Number("scene.margin", t.scene_box.margin);
  r.Flag("shadow.predict", t.predicted_shadows.enabled, {.reference = "false"});
  r.Number("shadow.grid", t.predicted_shadows.grid);
  r.Number("shadow.rays", t.predicted_shadows.rays);
  r.Number("shadow.max_occluded", t.predicted_shadows.max_occluded);
  r.Number("shadow.dilation", t.predicted_shadows.dilation);
  r.Flag("solid.prior", t.solid_prior.enabled, {.reference = "false"});
  r.Number("solid.points", t.solid_prior.points);
  r.Number("solid.margin", t.solid_prior.margin);
  r.Number("solid.min_views", t.solid_prior.min_views);
  r.Number("solid.weight", t.solid_prior.weight);
  r.Flag("train.detector_guess", t.detector_guess, {.reference = "false"});
  r.Choice("train.gradient_mode", t.gradient_mode);
  r.Number("train.s_learning_rate", t.s_learning_rate);
  r.Number("train.bse_learning_rate", t.bse_learning_rate);
  r.Number("train.lr_warmup_steps", t.schedule.warmup_steps);
  r.Number("train.lr_warmup_start", t.schedule.warmup_start);
  r.Number("train.lr_final_factor", t.schedule.final_factor);
  r.Number("loss.depth", w.depth);
  r.Number("loss.eikonal", w.eikonal);
  r.Number("loss.bse", w.bse);
  r.Number("loss.reg", w.reg);
  r.Number("loss.sparse", w.sparse);
  r.Number("loss.shadow_alpha", w.shadow_alpha);
  r.Number("field.levels", t.field.levels);
  r.Number("field.features", t.field.features);
  r.Number("field.log2_table_size", t.field.log2_table_size);
  r.Number("field.base_resolution", t.field.base_resolution);
  r.Number("field.per_level_scale", t.field.per_level_scale);
  r.Number("field.hidden", t.field.hidden);
  r.Choice("field.activation", t.field.activation);
  r.Number("field.softplus_beta", t.field.softplus_beta);
  r.Number("field.learning_rate", t.field.learning_rate);
  r.Number("field.weight_decay", t.field.weight_decay);
  r.Number("field.threads", t.field.threads, kNotInCheckpoint);
  r.Number("field.seed", t.field.seed);
  r.Number("render.step", t.march.step);
  r.Number("render.step_pixels", t.step_pixels, {.before_recorded = "0"});
  r.Flag("render.stratified", t.march.stratified);
  r.Number("render.initial_rays", t.rays.initial_rays);
  r.Number("render.max_rays", t.rays.max_rays);
  r.Number("render.target_samples", t.rays.target_samples, {.reference = "262144"});
  r.Number("render.anneal_end_step", t.anneal.end_step);
  r.Number("neus.initial_variance", t.initial_variance);
  r.Number("occupancy.resolution", t.occupancy.resolution);
  r.Number("occupancy.threshold", t.occupancy.threshold);
  r.Number("occupancy.decay", t.occupancy.decay, {.reference = "0.95"});
  r.Number("occupancy.update_interval", t.occupancy.update_interval);
  r.Number("occupancy.warmup_steps", t.occupancy.warmup_steps);
  r.Number("occupancy.stop_transmittance", t.occupancy.stop_transmittance, {.reference = "0"});
}

}  // namespace semfield
