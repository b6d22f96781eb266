#include "semfield/core/error.h"

namespace semfield {

void ThrowFileError(const std::filesystem::path& path, const std::string& what) {
  throw InputError(path.string() + ": " + what);
}

void ThrowSettingError(const std::string& key, const std::string& what) {
  throw InputError("setting '" + key + "': " + what);
}

void ThrowSettingError(std::string_view prefix, std::string_view name, const std::string& what) {
  ThrowSettingError(std::string(prefix) + std::string(name), what);
}

}  // namespace semfield
