#pragma once
// YAML documents from users (scene.yaml, config files) through yaml-cpp, bounded: a file
// larger than any settings file, or a document whose node graph expands (through aliases
// that refer to aliases, the "billion laughs") beyond a few times what any of ours holds,
// is an InputError instead of gigabytes and minutes of walking.
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include <yaml-cpp/yaml.h>

namespace semfield {

inline constexpr std::size_t kMostYamlBytes = 1 << 20;
inline constexpr std::size_t kMostYamlNodes = 100000;  // visits of a full walk, aliases expanded

// `what` names the source in messages; the errors are "<what>: ...".
YAML::Node ParseYaml(std::string_view text, const std::string& what);
YAML::Node ReadYamlFile(const std::filesystem::path& path);

}  // namespace semfield
