// JSON (RFC 8259) for the series manifest, without a JSON library in the format library:
// a strict parser (no comments, no trailing commas, no duplicate keys, depth at most 64,
// numbers kept as written and converted exactly on request) and the two writers the
// manifest needs. Locale-independent (std::from_chars / std::to_chars).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "brickfmt/status.hpp"

namespace brickfmt::detail {

struct JsonMember;

struct JsonValue {
  enum class Kind { kNull, kBool, kNumber, kString, kArray, kObject };
  Kind kind = Kind::kNull;
  bool boolean = false;
  std::string text;                 // kString: decoded; kNumber: as written
  std::vector<JsonValue> items;     // kArray
  std::vector<JsonMember> members;  // kObject, in order

  const JsonValue* find(std::string_view key) const;  // kObject's member, or null
  // kNumber, when it is exactly such a value (an integer without fraction or exponent
  // for the integer forms; a finite double for as_double); nullopt otherwise.
  std::optional<std::int64_t> as_int64() const;
  std::optional<std::uint64_t> as_uint64() const;
  std::optional<double> as_double() const;
  const std::string* as_string() const { return kind == Kind::kString ? &text : nullptr; }
};

// A kObject's member. Not a std::pair: Clang (the fuzz build) rejects a pair of a type
// still being defined, which libstdc++ 12 instantiates for JsonValue's implicit members.
struct JsonMember {
  std::string key;
  JsonValue value;
};

// Errors: kCorrupt naming the byte offset and what was expected.
Result<JsonValue> parse_json(std::string_view text);

std::string json_string(std::string_view s);  // quoted, with the escapes JSON needs
std::string json_number(double v);            // the shortest text that reads back as v (finite v)

}  // namespace brickfmt::detail
