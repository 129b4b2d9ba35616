// Names of enum values on the command line and in reports, from one table per
// enum: the same table parses an option, prints the value back (text, JSON,
// CSV) and lists the choices in the error message, so the three cannot drift.
//
//   constexpr brickcli::EnumName<Mode> kModeNames[] = {{Mode::kA, "a"}, {Mode::kB, "b"}};
//   auto m = brickcli::parse_name(kModeNames, "b");          // Mode::kB
//   brickcli::name_of(kModeNames, Mode::kA);                 // "a"
//   "--mode must be " + brickcli::choices_text(kModeNames);  // "--mode must be a or b"
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace brickcli {

template <class E>
struct EnumName {
  E value;
  const char* name;
};

// The name of `value`; "?" for a value the table lacks (a bug: every table lists its enum whole).
template <class E, std::size_t N>
const char* name_of(const EnumName<E> (&table)[N], E value) {
  for (const EnumName<E>& e : table)
    if (e.value == value) return e.name;
  return "?";
}

// The value named `text` exactly; nullopt for any other text.
template <class E, std::size_t N>
std::optional<E> parse_name(const EnumName<E> (&table)[N], std::string_view text) {
  for (const EnumName<E>& e : table)
    if (text == e.name) return e.value;
  return std::nullopt;
}

// "a, b or c", for error messages.
template <class E, std::size_t N>
std::string choices_text(const EnumName<E> (&table)[N]) {
  std::string out;
  for (std::size_t i = 0; i < N; ++i) out += std::string(i == 0 ? "" : i + 1 == N ? " or " : ", ") + table[i].name;
  return out;
}

}  // namespace brickcli
