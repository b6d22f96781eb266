#pragma once
// Names of an enum's values, for files, settings and messages: one table per enum, declared
// next to it as a specialisation of EnumNames, and these two functions for every such enum.
//
//   template <> struct EnumNames<Projection> {
//     static constexpr std::string_view kWhat = "projection";
//     static constexpr EnumName<Projection> kNames[] = {{Projection::kOrthographic,
//     "orthographic"},
//                                                       {Projection::kPinhole, "pinhole"}};
//   };
#include <stdexcept>
#include <string>
#include <string_view>

#include "semfield/core/error.h"

namespace semfield {

template <typename E>
struct EnumName {
  E value;
  std::string_view name;
};

template <typename E>
struct EnumNames;

template <typename E>
concept NamedEnum = requires {
  EnumNames<E>::kWhat;
  EnumNames<E>::kNames;
};

template <NamedEnum E>
std::string_view ToString(E value) {
  for (const EnumName<E>& n : EnumNames<E>::kNames)
    if (n.value == value) return n.name;
  throw std::logic_error("unnamed value of " + std::string(EnumNames<E>::kWhat));
}

// InputError "unknown <what> '<text>' (valid: a, b, c)" for a name not in the table.
template <NamedEnum E>
E ParseEnum(std::string_view text) {
  std::string valid;
  for (const EnumName<E>& n : EnumNames<E>::kNames) {
    if (n.name == text) return n.value;
    valid += (valid.empty() ? "" : ", ") + std::string(n.name);
  }
  throw InputError("unknown " + std::string(EnumNames<E>::kWhat) + " '" + std::string(text) +
                   "' (valid: " + valid + ")");
}

}  // namespace semfield
