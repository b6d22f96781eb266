// The settings table is the only list of settings: every key an options struct's Check()
// can name is a row a user can set, the checkpoint records exactly the rows marked so, and
// preset=reference sets the rows that say so.
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "semfield/pipeline/settings.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// What the library's sources say of every options struct's Check(prefix): the names it
// gives to ThrowSettingError under the prefix it was handed, the keys it names whole, and
// the members whose Check it calls with which prefix.
class CheckSources {
 public:
  CheckSources() {
    const fs::path root = fs::path(SEMFIELD_SOURCE_DIR) / "src" / "semfield";
    static const std::regex definition(R"re(\n\s*void\s+(\w+)::Check\(([^)]*)\)\s*const\s*\{)re");
    static const std::regex structure(R"re(\n(?:struct|class)\s+(\w+)\s*(?:final\s*)?\{)re");
    static const std::regex comment(R"re(//[^\n]*)re");
    for (const auto& entry : fs::recursive_directory_iterator(root)) {
      const std::string text = std::regex_replace(Slurp(entry.path()), comment, "");
      for (std::sregex_iterator it(text.begin(), text.end(), definition), end; it != end; ++it)
        bodies_[(*it)[1]] = Block(text, it->position(0) + it->length(0));
      for (std::sregex_iterator it(text.begin(), text.end(), structure), end; it != end; ++it)
        members_[(*it)[1]] = Block(text, it->position(0) + it->length(0));
    }
  }

  // Every key `type`'s Check names when handed `prefix`; a member whose type cannot be told
  // is a test failure naming it.
  void Keys(const std::string& type, const std::string& prefix, std::set<std::string>& keys) const {
    if (type.empty()) return;  // TypeOf failed, saying why
    const auto body_it = bodies_.find(type);
    ASSERT_NE(body_it, bodies_.end()) << "no definition of " << type << "::Check";
    std::string body = body_it->second;
    static const std::regex whole(
        R"re(ThrowSettingError\(\s*"([a-z_]+\.[a-z0-9_.]*)"\s*,\s*"(\w+)")re");
    static const std::regex single(R"re(ThrowSettingError\(\s*"([a-z_]+\.[a-z0-9_.]+)"\s*,)re");
    for (std::sregex_iterator it(body.begin(), body.end(), whole), end; it != end; ++it)
      keys.insert(std::string((*it)[1]) + std::string((*it)[2]));
    body = std::regex_replace(body, whole, "");
    for (std::sregex_iterator it(body.begin(), body.end(), single), end; it != end; ++it)
      keys.insert((*it)[1]);
    // Names under the prefix: ThrowSettingError(prefix, "name", ...) and helpers that pass a
    // name on to it (non_negative(depth, "depth")).
    if (std::regex_search(body, std::regex(R"re(ThrowSettingError\(\s*prefix\s*,)re"))) {
      static const std::regex name(R"re("([a-z][a-z0-9_]*)"\s*[,)])re");
      for (std::sregex_iterator it(body.begin(), body.end(), name), end; it != end; ++it)
        keys.insert(prefix + std::string((*it)[1]));
    }
    // Checks of members: x.Check("p."), x->Check(), x.Check(prefix), Type{...}.Check(prefix).
    static const std::regex child(
        R"re((\w+)\s*(?:\.|->)\s*Check\(\s*("[a-z0-9_.]*"|prefix)?\s*\))re");
    for (std::sregex_iterator it(body.begin(), body.end(), child), end; it != end; ++it) {
      const std::string argument = (*it)[2];
      const std::string child_prefix = argument == "prefix" ? prefix
                                       : argument.empty()   ? std::string()
                                                          : argument.substr(1, argument.size() - 2);
      Keys(TypeOf((*it)[1], type, body), child_prefix, keys);
    }
    static const std::regex temporary(R"re(\b([A-Z]\w+)\{[^}]*\}\.Check\(\s*prefix\s*\))re");
    for (std::sregex_iterator it(body.begin(), body.end(), temporary), end; it != end; ++it)
      Keys((*it)[1], prefix, keys);
  }

 private:
  // The text from `from` (just past an opening brace) to its closing brace.
  static std::string Block(const std::string& text, std::size_t from) {
    std::size_t at = from;
    for (int depth = 1; depth > 0 && at < text.size(); ++at)
      depth += text[at] == '{' ? 1 : text[at] == '}' ? -1 : 0;
    return text.substr(from, at - from);
  }

  // The type of `name` in `owner`'s Check: a local of its body, else a member of the struct.
  std::string TypeOf(const std::string& name, const std::string& owner,
                     const std::string& body) const {
    const std::regex declared(R"re((?:std::optional<\s*)?\b([A-Z]\w+)\s*>?\s+)re" + name +
                              R"re(\s*(?:[=;{]))re");
    std::smatch match;
    for (const std::string* scope : {&body, Find(members_, owner)})
      if (scope && std::regex_search(*scope, match, declared) && bodies_.count(match[1]))
        return match[1];
    ADD_FAILURE() << "the type of '" << name << "' in " << owner << "::Check";
    return "";
  }

  static const std::string* Find(const std::map<std::string, std::string>& map,
                                 const std::string& key) {
    const auto it = map.find(key);
    return it == map.end() ? nullptr : &it->second;
  }

  std::map<std::string, std::string> bodies_;   // type → its Check's body
  std::map<std::string, std::string> members_;  // type → its struct's body
};

ReconstructionOptions Defaults() {
  ReconstructionOptions options;
  options.training.weights = options.training.WeightsFor(SpecimenClass::kOther);
  return options;
}

TEST(SettingsTable, EveryKeyThatCheckNamesIsARowOfTheTable) {
  std::set<std::string> keys;
  CheckSources().Keys("ReconstructionOptions", "", keys);
  ASSERT_GT(keys.size(), 50u);  // the walk reached the sub-structs (field., render., ...)
  EXPECT_TRUE(keys.count("loss.shadow_alpha")) << "LossWeights::Check was not reached";
  EXPECT_TRUE(keys.count("scene.lower_quantile")) << "SceneBoxOptions::Check was not reached";
  ReconstructionOptions options = Defaults();
  const SettingsTable table = ReconstructionSettingsTable(options);
  for (const std::string& key : keys)
    EXPECT_TRUE(table.Find(key)) << key << ": Check() names it, but no user can set it";
}

TEST(SettingsTable, TheSceneBoxQuantilesAndPointsAreSettable) {
  ReconstructionOptions options = Defaults();
  ApplyOverride(options, "scene.lower_quantile=0.01");
  ApplyOverride(options, "scene.upper_quantile=0.99");
  ApplyOverride(options, "scene.max_points_per_view=1234");
  EXPECT_EQ(options.training.scene_box.lower_quantile, 0.01);
  EXPECT_EQ(options.training.scene_box.upper_quantile, 0.99);
  EXPECT_EQ(options.training.scene_box.max_points_per_view, 1234);
  const std::string config = DumpConfig(options);
  EXPECT_NE(config.find("scene.max_points_per_view: 1234\n"), std::string::npos) << config;
  // Read back from config.yaml's text, the same values.
  ReconstructionOptions again = Defaults();
  ApplyConfigText(again, config, "config.yaml");
  EXPECT_EQ(again.training.scene_box.max_points_per_view, 1234);
  EXPECT_EQ(again.training.scene_box.lower_quantile, 0.01);
  // Their ranges are Check()'s, naming the key that is out of range.
  ApplyOverride(options, "scene.upper_quantile=0.005");
  try {
    options.Check();
    FAIL() << "upper quantile below the lower";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'scene.upper_quantile'"), std::string::npos) << e.what();
  }
}

TEST(SettingsTable, TheCheckpointRecordsTheRowsMarkedSo) {
  ReconstructionOptions options = Defaults();
  const std::map<std::string, std::string> recorded =
      options.training.StateSettings(*options.training.weights);
  const SettingsTable table = ReconstructionSettingsTable(options);
  std::set<std::string> marked;
  for (const auto& [key, row] : table.rows())
    if (row.in_checkpoint) marked.insert(key);
  std::set<std::string> keys;
  for (const auto& [key, value] : recorded) {
    keys.insert(key);
    EXPECT_EQ(value, table.Find(key)->get()) << key;
  }
  EXPECT_EQ(keys, marked);
  // What may change between a checkpoint and its resume is not recorded.
  for (const char* free : {"train.steps", "field.threads", "train.checkpoint_every",
                           "train.log_every", "extract.resolution", "output.view_map_stride"})
    EXPECT_FALSE(recorded.count(free)) << free;
  EXPECT_TRUE(recorded.count("scene.upper_quantile"));
}

TEST(SettingsTable, ThePresetSetsTheReferenceRowsAndLaterKeysWin) {
  ReconstructionOptions options = Defaults();
  ApplyConfigText(options, "preset: reference\nsolid.prior: true\n", "test");
  EXPECT_EQ(options.training.rays.target_samples, 262144);
  EXPECT_FALSE(options.training.lazy_adam);
  EXPECT_FALSE(options.drop_unseen);
  EXPECT_TRUE(options.training.solid_prior.enabled);  // after the preset
  int rows = 0;
  const SettingsTable table = ReconstructionSettingsTable(options);
  for (const auto& [key, row] : table.rows())
    if (row.reference) {
      ++rows;
      if (key != "solid.prior") EXPECT_EQ(row.get(), *row.reference) << key;
    }
  EXPECT_EQ(rows, 15);
}

TEST(SettingsTable, WhatTheMeshKeepsIsAChoiceOfTwo) {
  ReconstructionOptions options = Defaults();
  EXPECT_EQ(options.keep, SurfaceKeep::kAll);
  ApplyOverride(options, "extract.keep=supported");
  EXPECT_EQ(options.keep, SurfaceKeep::kSupported);
  EXPECT_NE(DumpConfig(options).find("extract.keep: supported\n"), std::string::npos);
  try {
    ApplyOverride(options, "extract.keep=some");
    FAIL() << "extract.keep=some was accepted";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("'extract.keep'"), std::string::npos) << message;
    EXPECT_NE(message.find("supported"), std::string::npos) << message;
  }
}

TEST(SettingsTable, AnUnknownKeyListsTheValidOnes) {
  ReconstructionOptions options = Defaults();
  try {
    ApplyOverride(options, "scene.lower_quantil=0.1");
    FAIL();
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("'scene.lower_quantil': unknown key"), std::string::npos) << message;
    EXPECT_NE(message.find("scene.lower_quantile"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace semfield
