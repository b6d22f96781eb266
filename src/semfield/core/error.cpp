#include "semfield/core/error.h"

namespace semfield {

void ThrowFileError(const std::filesystem::path& path, const std::string& what) {
  throw InputError(path.string() + ": " + what);
}

void ThrowSettingError(const std::string& key, const std::string& what) {
  throw InputError("setting '" + key + "': " + what);
}

}  // namespace semfield
