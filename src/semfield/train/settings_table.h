#pragma once
// The settings table: one row per setting a user can set as a dotted key (train.steps,
// field.levels, ...), bound to the options struct that holds it. A row says how its value
// reads and writes as text and what else it is: whether a checkpoint records it (the
// training state's meaning depends on it, so a resume compares it), the value a checkpoint
// written before the setting existed implies, and the value `preset=reference` gives it.
// This module holds the rows of TrainingOptions; pipeline/settings.h adds those of the
// reconstruction around the training (checkpoints, extraction, outputs). There is no other
// list of settings.
#include <charconv>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "semfield/core/error.h"
#include "semfield/train/training_options.h"

namespace semfield {

// What a row is besides its value.
struct SettingAttributes {
  // A checkpoint records the value and a resume must match it.
  bool in_checkpoint = true;
  // For a row added after checkpoints began to record settings: the value that behaves as
  // the code before it (a checkpoint that lacks the row was written under it).
  std::optional<std::string> before_recorded;
  // What `preset=reference` sets: the public reference implementation's choice, where it
  // differs from ours (docs/reconstruction.md).
  std::optional<std::string> reference;
};

struct SettingRow : SettingAttributes {
  std::string key;
  std::function<void(const std::string&)> set;  // parses (InputError naming the key)
  std::function<std::string()> get;             // the value as set would read it back
};

// Rows in key order; their set and get refer to the bound options.
class SettingsTable {
 public:
  void Add(std::string key, std::function<void(const std::string&)> set,
           std::function<std::string()> get, SettingAttributes attributes);
  // InputError naming the key, listing the valid keys when it is unknown.
  void Set(const std::string& key, const std::string& value);
  const SettingRow* Find(const std::string& key) const;
  const std::map<std::string, SettingRow>& rows() const { return rows_; }

  // Text parsers for the rows' values, as typed; ranges are the options' Check().
  template <typename T>
  void Number(const std::string& key, T& field, SettingAttributes attributes = {});
  void Flag(const std::string& key, bool& field, SettingAttributes attributes = {});
  template <NamedEnum E>
  void Choice(const std::string& key, E& field, SettingAttributes attributes = {});

 private:
  std::map<std::string, SettingRow> rows_;
};

// The rows of `options` and its resolved loss `weights`, keyed as TrainingOptions::Check
// names them.
void AddTrainingSettings(SettingsTable& table, TrainingOptions& options, LossWeights& weights);

template <typename T>
void SettingsTable::Number(const std::string& key, T& field, SettingAttributes attributes) {
  Add(
      key,
      [&field, key](const std::string& text) {
        T value{};
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, value);
        if (ec != std::errc() || ptr != end)
          ThrowSettingError(key, "'" + text + "' is not a valid number");
        field = value;
      },
      [&field] { return fmt::format("{}", field); }, std::move(attributes));
}

template <NamedEnum E>
void SettingsTable::Choice(const std::string& key, E& field, SettingAttributes attributes) {
  Add(
      key,
      [&field, key](const std::string& text) {
        try {
          field = ParseEnum<E>(text);
        } catch (const InputError& e) {
          ThrowSettingError(key, e.what());
        }
      },
      [&field] { return std::string(ToString(field)); }, std::move(attributes));
}

}  // namespace semfield
