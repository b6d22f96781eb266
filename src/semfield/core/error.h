#pragma once
// The two error channels of the library (see STYLE.md): bad input or settings are reported
// as InputError with the file or setting named; a broken internal contract is a
// std::logic_error. Nothing in the library aborts the process.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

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

// "setting '<prefix><name>': <what>". An options struct's Check(prefix) names its own fields;
// the caller passes the prefix under which its user sets them ("field." for field.levels), so
// that the message names the key the user typed.
[[noreturn]] void ThrowSettingError(std::string_view prefix, std::string_view name,
                                    const std::string& what);

}  // namespace semfield
