#include "semfield/pipeline/settings.h"

#include <charconv>
#include <functional>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "semfield/core/error.h"
#include "semfield/io/yaml_file.h"

namespace semfield {
namespace {

struct Entry {
  std::function<void(const std::string&)> set;
  std::function<std::string()> get;
};
using Registry = std::map<std::string, Entry>;

template <typename T>
T ParseNumber(const std::string& key, const std::string& text) {
  T value{};
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end)
    ThrowSettingError(key, "'" + text + "' is not a valid number");
  return value;
}

// The value as typed; its range is the options' Check() (the one place ranges live).
template <typename T>
void Number(Registry& r, const std::string& key, T& field) {
  r[key] = {[&field, key](const std::string& text) { field = ParseNumber<T>(key, text); },
            [&field] { return fmt::format("{}", field); }};
}

void Flag(Registry& r, const std::string& key, bool& field) {
  r[key] = {[&field, key](const std::string& text) {
              if (text == "true" || text == "1" || text == "on")
                field = true;
              else if (text == "false" || text == "0" || text == "off")
                field = false;
              else
                ThrowSettingError(key, "'" + text + "' is not true or false");
            },
            [&field] { return std::string(field ? "true" : "false"); }};
}

template <NamedEnum E>
void Choice(Registry& r, const std::string& key, E& field) {
  r[key] = {[&field, key](const std::string& text) {
              try {
                field = ParseEnum<E>(text);
              } catch (const InputError& e) {
                ThrowSettingError(key, e.what());
              }
            },
            [&field] { return std::string(ToString(field)); }};
}

// The keys are the prefixes the options' Check() hands out (TrainingOptions::Check,
// ReconstructionOptions::Check) followed by the field's name, so that a range error names
// the key bound here.
Registry MakeRegistry(ReconstructionOptions& c) {
  Registry r;
  TrainingOptions& t = c.training;
  if (!t.weights) throw std::logic_error("MakeRegistry: resolve training.weights before binding");
  LossWeights& w = *t.weights;
  Number(r, "train.steps", t.steps);
  Number(r, "train.seed", t.seed);
  Number(r, "train.bse_start_step", t.bse_start_step);
  Number(r, "train.shadow_mask_start_step", t.shadow_mask_start_step);
  Flag(r, "train.shadow_mask", t.shadow_mask);
  Flag(r, "train.lazy_adam", t.lazy_adam);
  Flag(r, "loss.depth_mean_over_sampled_rays", t.depth_mean_over_sampled_rays);
  Choice(r, "loss.depth_confidence", t.depth_confidence);
  Flag(r, "train.bse_lr_restart", t.bse_lr_restart);
  Flag(r, "loss.shadow_mask_signed_d", t.shadow_mask_signed_d);
  Flag(r, "train.decay_all_groups", t.decay_all_groups);
  Flag(r, "scene.cube", t.scene_box.cube);
  Number(r, "scene.common_view_fraction", t.scene_box.common_view_fraction);
  Flag(r, "shadow.predict", t.predicted_shadows.enabled);
  Number(r, "shadow.grid", t.predicted_shadows.grid);
  Number(r, "shadow.rays", t.predicted_shadows.rays);
  Number(r, "shadow.max_occluded", t.predicted_shadows.max_occluded);
  Number(r, "shadow.dilation", t.predicted_shadows.dilation);
  Flag(r, "solid.prior", t.solid_prior.enabled);
  Number(r, "solid.points", t.solid_prior.points);
  Number(r, "solid.margin", t.solid_prior.margin);
  Number(r, "solid.min_views", t.solid_prior.min_views);
  Number(r, "solid.weight", t.solid_prior.weight);
  Flag(r, "train.detector_guess", t.detector_guess);
  Choice(r, "train.gradient_mode", t.gradient_mode);
  Number(r, "train.s_learning_rate", t.s_learning_rate);
  Number(r, "train.bse_learning_rate", t.bse_learning_rate);
  Number(r, "train.lr_warmup_steps", t.schedule.warmup_steps);
  Number(r, "train.lr_warmup_start", t.schedule.warmup_start);
  Number(r, "train.lr_final_factor", t.schedule.final_factor);
  Number(r, "train.checkpoint_every", c.checkpoint_every);
  Number(r, "train.log_every", c.log_every);
  Number(r, "loss.depth", w.depth);
  Number(r, "loss.eikonal", w.eikonal);
  Number(r, "loss.bse", w.bse);
  Number(r, "loss.reg", w.reg);
  Number(r, "loss.sparse", w.sparse);
  Number(r, "loss.shadow_alpha", w.shadow_alpha);
  Number(r, "field.levels", t.field.levels);
  Number(r, "field.features", t.field.features);
  Number(r, "field.log2_table_size", t.field.log2_table_size);
  Number(r, "field.base_resolution", t.field.base_resolution);
  Number(r, "field.per_level_scale", t.field.per_level_scale);
  Number(r, "field.hidden", t.field.hidden);
  Choice(r, "field.activation", t.field.activation);
  Number(r, "field.softplus_beta", t.field.softplus_beta);
  Number(r, "field.learning_rate", t.field.learning_rate);
  Number(r, "field.weight_decay", t.field.weight_decay);
  Number(r, "field.threads", t.field.threads);
  Number(r, "field.seed", t.field.seed);
  Number(r, "render.step", t.march.step);
  Number(r, "render.step_pixels", t.step_pixels);
  Flag(r, "render.stratified", t.march.stratified);
  Number(r, "render.initial_rays", t.rays.initial_rays);
  Number(r, "render.max_rays", t.rays.max_rays);
  Number(r, "render.target_samples", t.rays.target_samples);
  Number(r, "render.anneal_end_step", t.anneal.end_step);
  Number(r, "neus.initial_variance", t.initial_variance);
  Number(r, "occupancy.resolution", t.occupancy.resolution);
  Number(r, "occupancy.threshold", t.occupancy.threshold);
  Number(r, "occupancy.decay", t.occupancy.decay);
  Number(r, "occupancy.update_interval", t.occupancy.update_interval);
  Number(r, "occupancy.warmup_steps", t.occupancy.warmup_steps);
  Number(r, "occupancy.stop_transmittance", t.occupancy.stop_transmittance);
  Number(r, "scene.training_half_extent", t.training_half_extent);
  Number(r, "scene.margin", t.scene_box.margin);
  Number(r, "extract.resolution", c.extract.resolution);
  Number(r, "extract.coarse_resolution", c.extract.coarse_resolution);
  Number(r, "extract.margin", c.extract.margin);
  Number(r, "extract.band", c.extract.band);
  Flag(r, "extract.drop_unseen", c.drop_unseen);
  Number(r, "output.view_map_stride", c.view_map_stride);
  return r;
}

// `preset=reference`: the public reference implementation's choices where ours differ
// (docs/reconstruction.md lists what remains different). Keys after it still override them.
// The preset is not a setting of its own: config.yaml records the values it set.
// clang-format off
constexpr std::pair<const char*, const char*> kReferencePreset[] = {
    {"render.target_samples", "262144"},
    {"occupancy.stop_transmittance", "0"},
    {"occupancy.decay", "0.95"},
    {"train.lazy_adam", "false"},
    {"train.decay_all_groups", "true"},
    {"train.bse_lr_restart", "true"},
    {"train.detector_guess", "false"},
    {"loss.depth_mean_over_sampled_rays", "true"},
    {"loss.shadow_mask_signed_d", "true"},
    {"scene.cube", "true"},
    {"scene.common_view_fraction", "0"},
    {"shadow.predict", "false"},
    {"solid.prior", "false"},
    {"extract.drop_unseen", "false"},
};
// clang-format on

void Set(Registry& registry, const std::string& key, const std::string& value) {
  if (key == "preset") {
    if (value != "reference")
      ThrowSettingError(key, "'" + value + "' is not a preset (valid: reference)");
    for (const auto& [k, v] : kReferencePreset) registry.at(k).set(v);
    return;
  }
  const auto it = registry.find(key);
  if (it == registry.end()) {
    std::string valid = "preset";
    for (const auto& [k, e] : registry) valid += ", " + k;
    ThrowSettingError(key, "unknown key (valid: " + valid + ")");
  }
  it->second.set(value);
}

void Flatten(const YAML::Node& node, const std::string& prefix,
             std::vector<std::pair<std::string, std::string>>& out) {
  if (node.IsMap()) {
    for (const auto& kv : node)
      Flatten(
          kv.second,
          prefix.empty() ? kv.first.as<std::string>() : prefix + "." + kv.first.as<std::string>(),
          out);
  } else if (node.IsScalar()) {
    out.emplace_back(prefix, node.as<std::string>());
  } else {
    ThrowSettingError(prefix, "must be a single value");
  }
}

}  // namespace

namespace {

void ApplyConfig(ReconstructionOptions& config, const YAML::Node& root, const std::string& what) {
  std::vector<std::pair<std::string, std::string>> entries;
  try {
    if (!root.IsNull()) Flatten(root, "", entries);
    Registry registry = MakeRegistry(config);
    for (const auto& [key, value] : entries) Set(registry, key, value);
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  } catch (const YAML::Exception& e) {
    throw InputError(what + ": " + e.what());
  }
}

}  // namespace

void ApplyConfigFile(ReconstructionOptions& config, const std::filesystem::path& path) {
  ApplyConfig(config, ReadYamlFile(path), path.string());
}

void ApplyConfigText(ReconstructionOptions& config, std::string_view text,
                     const std::string& what) {
  ApplyConfig(config, ParseYaml(text, what), what);
}

void ApplyOverride(ReconstructionOptions& config, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("override '" + assignment + "' is not of the form key=value");
  Registry registry = MakeRegistry(config);
  Set(registry, assignment.substr(0, eq), assignment.substr(eq + 1));
}

std::string DumpConfig(ReconstructionOptions& config) {
  std::ostringstream out;
  for (const auto& [key, entry] : MakeRegistry(config)) out << key << ": " << entry.get() << "\n";
  return out.str();
}

ReconstructionOptions ReconstructionSettings(const Dataset& dataset, const std::string& config,
                                             const std::vector<std::string>& overrides) {
  ReconstructionOptions options;
  options.training.weights = options.training.WeightsFor(dataset.manifest.specimen);
  if (!config.empty()) ApplyConfigFile(options, config);
  for (const std::string& o : overrides) ApplyOverride(options, o);
  return options;
}

}  // namespace semfield
