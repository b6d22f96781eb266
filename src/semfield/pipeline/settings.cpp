#include "semfield/pipeline/settings.h"

#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "semfield/core/error.h"
#include "semfield/io/yaml_file.h"

namespace semfield {
namespace {

// The reconstruction's rows around the training's: checkpoints, progress, extraction,
// outputs. None is part of the training state.
void AddReconstructionSettings(SettingsTable& r, ReconstructionOptions& c) {
  const SettingAttributes kNotInCheckpoint{.in_checkpoint = false};
  r.Number("train.checkpoint_every", c.checkpoint_every, kNotInCheckpoint);
  r.Number("train.log_every", c.log_every, kNotInCheckpoint);
  r.Number("extract.resolution", c.extract.resolution, kNotInCheckpoint);
  r.Number("extract.coarse_resolution", c.extract.coarse_resolution, kNotInCheckpoint);
  r.Number("extract.margin", c.extract.margin, kNotInCheckpoint);
  r.Number("extract.band", c.extract.band, kNotInCheckpoint);
  r.Flag("extract.drop_unseen", c.drop_unseen, {.in_checkpoint = false, .reference = "false"});
  r.Choice("extract.keep", c.keep, kNotInCheckpoint);
  r.Number("output.view_map_stride", c.view_map_stride, kNotInCheckpoint);
}

void Set(SettingsTable& table, const std::string& key, const std::string& value) {
  if (key == "preset") {
    // Not a setting of its own: config.yaml records the values it set, and keys after it
    // still override them.
    if (value != "reference")
      ThrowSettingError(key, "'" + value + "' is not a preset (valid: reference)");
    for (const auto& [k, row] : table.rows())
      if (row.reference) row.set(*row.reference);
    return;
  }
  table.Set(key, value);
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

void ApplyConfig(ReconstructionOptions& config, const YAML::Node& root, const std::string& what) {
  std::vector<std::pair<std::string, std::string>> entries;
  try {
    if (!root.IsNull()) Flatten(root, "", entries);
    SettingsTable table = ReconstructionSettingsTable(config);
    for (const auto& [key, value] : entries) Set(table, key, value);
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
  SettingsTable table = ReconstructionSettingsTable(config);
  Set(table, assignment.substr(0, eq), assignment.substr(eq + 1));
}

SettingsTable ReconstructionSettingsTable(ReconstructionOptions& options) {
  if (!options.training.weights)
    throw std::logic_error("ReconstructionSettingsTable: resolve training.weights before binding");
  SettingsTable table;
  AddTrainingSettings(table, options.training, *options.training.weights);
  AddReconstructionSettings(table, options);
  return table;
}

std::string DumpConfig(const ReconstructionOptions& options) {
  ReconstructionOptions copy = options;
  const SettingsTable table = ReconstructionSettingsTable(copy);
  std::ostringstream out;
  for (const auto& [key, row] : table.rows()) out << key << ": " << row.get() << "\n";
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
