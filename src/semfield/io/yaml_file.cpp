#include "semfield/io/yaml_file.h"

#include <fstream>

#include "semfield/core/error.h"

namespace semfield {
namespace {

// Counts the nodes a full walk visits; an alias is visited as often as it is referred to.
void CountNodes(const YAML::Node& node, std::size_t& visits, const std::string& what) {
  if (++visits > kMostYamlNodes) {
    throw InputError(what + ": more than " + std::to_string(kMostYamlNodes) +
                     " YAML nodes once aliases are expanded (not a settings file)");
  }
  if (node.IsMap()) {
    for (const auto& entry : node) {
      CountNodes(entry.first, visits, what);
      CountNodes(entry.second, visits, what);
    }
  } else if (node.IsSequence()) {
    for (const auto& element : node) CountNodes(element, visits, what);
  }
}

}  // namespace

YAML::Node ParseYaml(std::string_view text, const std::string& what) {
  if (text.size() > kMostYamlBytes) {
    throw InputError(what + ": " + std::to_string(text.size()) + " bytes, more than a settings " +
                     "file holds (at most " + std::to_string(kMostYamlBytes) + ")");
  }
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw InputError(what + ": not valid YAML: " + e.what());
  }
  std::size_t visits = 0;
  CountNodes(root, visits, what);
  return root;
}

YAML::Node ReadYamlFile(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) ThrowFileError(path, "file does not exist");
  if (std::filesystem::is_directory(path)) ThrowFileError(path, "is a folder, not a YAML file");
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowFileError(path, "cannot open for reading");
  std::string text;
  char buffer[65536];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMostYamlBytes) break;
  }
  if (in.bad()) ThrowFileError(path, "read failed");
  return ParseYaml(text, path.string());
}

}  // namespace semfield
