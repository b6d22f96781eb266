#pragma once
// The settings of a reconstruction as dotted keys (train.steps, loss.bse, ...), read from a
// YAML file and from key=value overrides, bound to ReconstructionOptions through the one
// settings table (train/settings_table.h: the training's rows, and here the reconstruction's):
// the CLI's `semfield reconstruct` and the Python package's `semfield.reconstruct` share
// them. Values are parsed here; their ranges are checked by ReconstructionOptions::Check.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "semfield/pipeline/reconstruct.h"
#include "semfield/train/settings_table.h"

namespace semfield {

// options.training.weights must be set (the dataset's class defaults) before binding.
// Nested maps are flattened to dotted keys. Unknown keys and unreadable values are
// InputErrors naming the file and the key.
void ApplyConfigFile(ReconstructionOptions& options, const std::filesystem::path& path);
// The same from a document in memory; `what` names it in messages.
void ApplyConfigText(ReconstructionOptions& options, std::string_view text,
                     const std::string& what);
// "key=value"; the error names the key and lists the valid keys when it is unknown.
void ApplyOverride(ReconstructionOptions& options, const std::string& assignment);
// Every key with its current value, as YAML (config.yaml of a result).
std::string DumpConfig(const ReconstructionOptions& options);
// Every row of the reconstruction, bound to `options` (training.weights must be set).
SettingsTable ReconstructionSettingsTable(ReconstructionOptions& options);

// A dataset's settings: its specimen class's loss weights, then the YAML file `config` (none
// if empty), then the "key=value" `overrides` in order.
ReconstructionOptions ReconstructionSettings(const Dataset& dataset, const std::string& config,
                                             const std::vector<std::string>& overrides);

}  // namespace semfield
