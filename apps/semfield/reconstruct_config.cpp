#include "reconstruct_config.h"

#include <charconv>
#include <cmath>
#include <functional>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "semfield/core/error.h"

namespace semfield::cli {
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

template <typename T>
void Number(Registry& r, const std::string& key, T& field, T lo, T hi) {
  r[key] = {[&field, key, lo, hi](const std::string& text) {
              const T v = ParseNumber<T>(key, text);
              if (!(v >= lo && v <= hi))
                ThrowSettingError(key, fmt::format("{} is outside [{}, {}]", text, lo, hi));
              field = v;
            },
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

template <typename E>
void Choice(Registry& r, const std::string& key, E& field, E (*parse)(std::string_view),
            std::string_view (*print)(E)) {
  r[key] = {[&field, key, parse](const std::string& text) {
              try {
                field = parse(text);
              } catch (const InputError& e) {
                ThrowSettingError(key, e.what());
              }
            },
            [&field, print] { return std::string(print(field)); }};
}

Activation ParseActivation(std::string_view t) {
  if (t == "softplus") return Activation::kSoftplus;
  if (t == "relu") return Activation::kRelu;
  throw InputError("unknown activation '" + std::string(t) + "' (valid: softplus, relu)");
}
std::string_view ActivationName(Activation a) {
  return a == Activation::kRelu ? "relu" : "softplus";
}

Registry MakeRegistry(ReconstructConfig& c) {
  const double inf = INFINITY;
  Registry r;
  ReconstructionOptions& t = c.train;
  if (!t.weights) throw std::logic_error("ReconstructConfig: set train.weights before binding");
  LossWeights& w = *t.weights;
  Number(r, "train.steps", t.steps, 1, 10000000);
  Number<std::uint64_t>(r, "train.seed", t.seed, 0, UINT64_MAX);
  Number(r, "train.bse_start_step", t.bse_start_step, 0, 10000000);
  Number(r, "train.shadow_mask_start_step", t.shadow_mask_start_step, 0, 10000000);
  Flag(r, "train.shadow_mask", t.shadow_mask);
  Flag(r, "train.lazy_adam", t.lazy_adam);
  Choice(r, "train.gradient_mode", t.gradient_mode, &ParseGradientMode, &ToString);
  Number(r, "train.s_learning_rate", t.s_learning_rate, 0.0, 1.0);
  Number(r, "train.bse_learning_rate", t.bse_learning_rate, 0.0, 1.0);
  Number(r, "train.lr_warmup_steps", t.schedule.warmup_steps, 0, 10000000);
  Number(r, "train.lr_warmup_start", t.schedule.warmup_start, 1e-9, 1.0);
  Number(r, "train.lr_final_factor", t.schedule.final_factor, 1e-9, 1.0);
  Number(r, "train.checkpoint_every", c.checkpoint_every, 0, 10000000);
  Number(r, "train.log_every", c.log_every, 1, 10000000);
  Number(r, "loss.depth", w.depth, 0.0, inf);
  Number(r, "loss.eikonal", w.eikonal, 0.0, inf);
  Number(r, "loss.bse", w.bse, 0.0, inf);
  Number(r, "loss.reg", w.reg, 0.0, inf);
  Number(r, "loss.sparse", w.sparse, 0.0, inf);
  Number(r, "loss.shadow_alpha", w.shadow_alpha, 1e-9, inf);
  Number(r, "field.levels", t.field.levels, 1, 32);
  Number(r, "field.features", t.field.features, 1, 8);
  Number(r, "field.log2_table_size", t.field.log2_table_size, 4, 24);
  Number(r, "field.base_resolution", t.field.base_resolution, 1, 1 << 20);
  Number(r, "field.per_level_scale", t.field.per_level_scale, 1.0, 4.0);
  Number(r, "field.hidden", t.field.hidden, 1, 1024);
  Choice(r, "field.activation", t.field.activation, &ParseActivation, &ActivationName);
  Number(r, "field.softplus_beta", t.field.softplus_beta, 1e-6, 1e6);
  Number(r, "field.learning_rate", t.field.learning_rate, 0.0, 1.0);
  Number(r, "field.weight_decay", t.field.weight_decay, 0.0, 1.0);
  Number(r, "field.threads", t.field.num_threads, 0, 1024);
  Number(r, "field.seed", t.field.seed, std::uint64_t{0}, UINT64_MAX);
  Number(r, "render.step", t.march.step, 1e-6, 10.0);
  Flag(r, "render.stratified", t.march.stratified);
  Number(r, "render.initial_rays", t.rays.initial_rays, 1, 1 << 24);
  Number(r, "render.max_rays", t.rays.max_rays, 1, 1 << 24);
  Number<std::int64_t>(r, "render.target_samples", t.rays.target_samples, 1, std::int64_t{1} << 40);
  Number(r, "render.anneal_end_step", t.anneal.anneal_end, 0, 100000000);
  Number(r, "neus.initial_variance", t.initial_variance, -10.0, 10.0);
  Number(r, "occupancy.resolution", t.occupancy.resolution, 1, 1024);
  Number(r, "occupancy.threshold", t.occupancy.threshold, 0.0, 0.999);
  Number(r, "occupancy.decay", t.occupancy.decay, 0.0, 1.0);
  Number(r, "occupancy.update_interval", t.occupancy.update_interval, 1, 1000000);
  Number(r, "occupancy.warmup_steps", t.occupancy.warmup_steps, 0, 1000000);
  Number(r, "occupancy.stop_transmittance", t.occupancy.stop_transmittance, 0.0, 0.999);
  Number(r, "scene.training_half_extent", t.training_half_extent, 1e-6, 1e6);
  Number(r, "scene.margin", t.scene_box.margin, 0.0, 10.0);
  Number(r, "extract.resolution", c.extract.resolution, 16, 4096);
  Number(r, "extract.coarse_resolution", c.extract.coarse_resolution, 4, 1024);
  Number(r, "extract.margin", c.extract.margin, 0.0, 10.0);
  Number(r, "extract.band", c.extract.band, 1.0, 1000.0);
  Flag(r, "extract.drop_unseen", c.drop_unseen);
  Number(r, "output.view_map_stride", c.view_map_stride, 0, 1024);
  return r;
}

void Set(Registry& registry, const std::string& key, const std::string& value) {
  const auto it = registry.find(key);
  if (it == registry.end()) {
    std::string valid;
    for (const auto& [k, e] : registry) valid += (valid.empty() ? "" : ", ") + k;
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

void ApplyConfigFile(ReconstructConfig& config, const std::filesystem::path& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path.string());
  } catch (const YAML::Exception& e) {
    ThrowFileError(path, std::string("cannot read config: ") + e.what());
  }
  std::vector<std::pair<std::string, std::string>> entries;
  try {
    if (!root.IsNull()) Flatten(root, "", entries);
    Registry registry = MakeRegistry(config);
    for (const auto& [key, value] : entries) Set(registry, key, value);
  } catch (const InputError& e) {
    ThrowFileError(path, e.what());
  }
}

void ApplyOverride(ReconstructConfig& config, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("override '" + assignment + "' is not of the form key=value");
  Registry registry = MakeRegistry(config);
  Set(registry, assignment.substr(0, eq), assignment.substr(eq + 1));
}

std::string DumpConfig(ReconstructConfig& config) {
  std::ostringstream out;
  for (const auto& [key, entry] : MakeRegistry(config)) out << key << ": " << entry.get() << "\n";
  return out.str();
}

}  // namespace semfield::cli
