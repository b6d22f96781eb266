#pragma once
// The string helpers the readers of text formats share (vendor metadata, views.csv, OBJ/PLY).
#include <cctype>
#include <string>
#include <string_view>

namespace semfield {

// ASCII lower case; other bytes are kept.
inline std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Without the leading and trailing white space (space, tab, CR, LF, VT, FF).
inline std::string_view Trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

}  // namespace semfield
