#include "brickfmt/value_text.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

namespace brickfmt {

std::optional<std::uint64_t> parse_byte_size(std::string_view text) {
  std::string s(text);
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || errno != 0 || !(v >= 0) || !std::isfinite(v)) return std::nullopt;
  std::string unit(end);
  for (char& c : unit) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  double mult = 1;
  if (unit.empty() || unit == "b") {
    mult = 1;
  } else if (unit == "k" || unit == "kb" || unit == "kib") {
    mult = 1024.0;
  } else if (unit == "m" || unit == "mb" || unit == "mib") {
    mult = 1024.0 * 1024;
  } else if (unit == "g" || unit == "gb" || unit == "gib") {
    mult = 1024.0 * 1024 * 1024;
  } else if (unit == "t" || unit == "tb" || unit == "tib") {
    mult = 1024.0 * 1024 * 1024 * 1024;
  } else {
    return std::nullopt;
  }
  const double bytes = v * mult;
  if (bytes > 9.2e18) return std::nullopt;
  return static_cast<std::uint64_t>(bytes);
}

Result<std::vector<std::pair<std::string, std::string>>> parse_key_value_list(std::string_view text,
                                                                              std::string_view what) {
  std::vector<std::pair<std::string, std::string>> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t semi = std::min(text.find(';', start), text.size());
    const std::string_view item = text.substr(start, semi - start);
    start = semi + 1;
    if (item.empty()) continue;
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos || eq == 0) {
      return invalid_argument(std::string(what) + ": '" + std::string(item) + "' is not key=value");
    }
    out.emplace_back(item.substr(0, eq), item.substr(eq + 1));
  }
  return out;
}

std::optional<std::uint64_t> parse_decimal(std::string_view text, std::uint64_t max) {
  if (text.empty() || text.size() > 19 || text.find_first_not_of("0123456789") != std::string_view::npos) {
    return std::nullopt;
  }
  errno = 0;
  const std::uint64_t v = std::strtoull(std::string(text).c_str(), nullptr, 10);
  if (errno == ERANGE || v > max) return std::nullopt;
  return v;
}

namespace {
template <class T, class Parse>
std::optional<std::array<T, 3>> parse_vec3(std::string_view text, bool allow_scalar, Parse parse) {
  std::array<T, 3> out{};
  std::string s(text);
  for (char& c : s) {
    if (c == 'x' || c == 'X') c = ',';
  }
  std::size_t start = 0;
  int n = 0;
  while (n < 3) {
    const std::size_t comma = s.find(',', start);
    const std::string part = s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    auto v = parse(part);
    if (!v) return std::nullopt;
    out[n++] = *v;
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  // A third comma means a fourth (or an empty) element: reject.
  if (std::count(s.begin(), s.end(), ',') > 2) return std::nullopt;
  if (n == 1 && allow_scalar) return std::array<T, 3>{out[0], out[0], out[0]};
  if (n != 3) return std::nullopt;
  return out;
}
}  // namespace

std::optional<Vec3u> parse_vec3u_text(std::string_view text, bool allow_scalar) {
  return parse_vec3<std::uint64_t>(text, allow_scalar, [](const std::string& p) -> std::optional<std::uint64_t> {
    if (p.empty() || p.find_first_not_of("0123456789") != std::string::npos || p.size() > 18) return std::nullopt;
    return std::stoull(p);
  });
}

std::optional<Vec3d> parse_vec3d_text(std::string_view text, bool allow_scalar) {
  return parse_vec3<double>(text, allow_scalar, [](const std::string& p) -> std::optional<double> {
    char* end = nullptr;
    const double v = std::strtod(p.c_str(), &end);
    if (p.empty() || *end != '\0' || !std::isfinite(v)) return std::nullopt;
    return v;
  });
}

}  // namespace brickfmt
