#pragma once
// The two error channels of the library (see STYLE.md): bad input or settings are reported
// as InputError with the file or setting named; a broken internal contract is a
// std::logic_error. Nothing in the library aborts the process.
#include <filesystem>
#include <stdexcept>
#include <string>

namespace semfield {

// Bad data or a bad setting from the user. The message names what is wrong and where.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "<path>: <what>" — the prefix every file-related error message carries.
[[noreturn]] void ThrowFileError(const std::filesystem::path& path, const std::string& what);

// "setting '<key>': <what>".
[[noreturn]] void ThrowSettingError(const std::string& key, const std::string& what);

}  // namespace semfield
