// HTTP byte ranges (RFC 9110 §14): parse a Range header against a
// representation's length and decide what to send — the whole representation
// (no Range, or one this server must ignore), one or more parts (206), or
// nothing (416). Pure: no I/O, so the rules are unit-tested on their own.
//
//   auto d = brickserve::decide_ranges(range_header_value, body_length);
//   if (d.kind == RangeDecision::kParts) for (auto& p : d.parts) send(p.first, p.length);
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

namespace brickserve {

struct ByteRange {
  std::uint64_t first = 0;   // offset of the first byte
  std::uint64_t length = 0;  // > 0
  std::uint64_t last() const { return first + length - 1; }
};

struct RangeDecision {
  enum Kind { kWhole, kParts, kUnsatisfiable } kind = kWhole;
  // kParts: sorted, non-overlapping and non-adjacent (overlapping or touching
  // ranges are coalesced, as §14.2 permits), each inside [0, length).
  std::vector<ByteRange> parts;
};

// At most this many range-specs in one header; more is an "excessive" request
// (§15.5.17), answered 416 rather than spent on.
inline constexpr std::size_t kMaxRangeSpecs = 256;

// `header`: the Range field value (empty when absent). `length`: the
// representation's length in bytes.
//  - no header, a unit other than "bytes", or a syntactically invalid value:
//    kWhole (§14.2: a server ignores what it cannot honour);
//  - otherwise the satisfiable specs, clamped to the length, coalesced;
//  - none satisfiable (every first-pos ≥ length, a suffix of 0, or an empty
//    representation), or more than kMaxRangeSpecs specs: kUnsatisfiable.
RangeDecision decide_ranges(std::string_view header, std::uint64_t length);

}  // namespace brickserve
