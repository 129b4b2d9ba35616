#include "byte_ranges.hpp"

#include <algorithm>
#include <optional>

namespace brickserve {

namespace {

bool is_ows(char c) { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_ows(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_ows(s.back())) s.remove_suffix(1);
  return s;
}

// 1*DIGIT as an unsigned 64-bit value; values that do not fit saturate (a
// first-pos past any real length is then simply unsatisfiable).
std::optional<std::uint64_t> parse_digits(std::string_view s) {
  if (s.empty()) return std::nullopt;
  std::uint64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return std::nullopt;
    const std::uint64_t d = static_cast<std::uint64_t>(c - '0');
    v = v > (UINT64_MAX - d) / 10 ? UINT64_MAX : v * 10 + d;
  }
  return v;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

}  // namespace

RangeDecision decide_ranges(std::string_view header, std::uint64_t length) {
  RangeDecision whole;
  const std::size_t eq = header.find('=');
  if (header.empty() || eq == std::string_view::npos) return whole;
  if (!iequals(trim(header.substr(0, eq)), "bytes")) return whole;  // unknown unit: ignore
  std::string_view rest = header.substr(eq + 1);

  std::vector<ByteRange> parts;
  std::size_t specs = 0;
  bool any_spec = false;
  while (true) {
    const std::size_t comma = rest.find(',');
    const std::string_view spec = trim(rest.substr(0, comma));
    // Empty list elements are allowed by the list syntax (§5.6.1) and skipped.
    if (!spec.empty()) {
      any_spec = true;
      if (++specs > kMaxRangeSpecs) return {RangeDecision::kUnsatisfiable, {}};
      const std::size_t dash = spec.find('-');
      if (dash == std::string_view::npos) return whole;
      const std::string_view a = spec.substr(0, dash), b = spec.substr(dash + 1);
      if (a.empty()) {  // suffix-range: the last b bytes
        const auto n = parse_digits(b);
        if (!n) return whole;
        if (*n > 0 && length > 0) {
          const std::uint64_t len = std::min(*n, length);
          parts.push_back({length - len, len});
        }
      } else {
        const auto first = parse_digits(a);
        if (!first) return whole;
        std::uint64_t last = UINT64_MAX;
        if (!b.empty()) {
          const auto l = parse_digits(b);
          if (!l) return whole;
          last = *l;
        }
        if (last < *first) return whole;  // invalid range-spec: the whole header is invalid
        if (*first < length) parts.push_back({*first, std::min(last, length - 1) - *first + 1});
      }
    }
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  if (!any_spec) return whole;
  if (parts.empty()) return {RangeDecision::kUnsatisfiable, {}};
  std::sort(parts.begin(), parts.end(), [](const ByteRange& x, const ByteRange& y) { return x.first < y.first; });
  std::vector<ByteRange> merged;
  for (const ByteRange& p : parts) {
    if (!merged.empty() && p.first <= merged.back().last() + 1) {
      const std::uint64_t end = std::max(merged.back().last(), p.last());
      merged.back().length = end - merged.back().first + 1;
    } else {
      merged.push_back(p);
    }
  }
  return {RangeDecision::kParts, std::move(merged)};
}

}  // namespace brickserve
