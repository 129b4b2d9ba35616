#include "importer_common.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>

namespace brickconv::detail {

using brickfmt::Result;
using brickfmt::Status;

std::string_view trim(std::string_view s) {
  const char* ws = " \t\r\n\f\v";
  const std::size_t b = s.find_first_not_of(ws);
  if (b == std::string_view::npos) return {};
  const std::size_t e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

std::string to_lower(std::string_view s) {
  std::string r(s);
  for (char& c : r) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

bool iequals(std::string_view a, std::string_view b) { return a.size() == b.size() && to_lower(a) == to_lower(b); }

bool ends_with_ci(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && iequals(s.substr(s.size() - suffix.size()), suffix);
}

std::vector<std::string_view> split_ws(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    const std::size_t b = i;
    while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    if (i > b) out.push_back(s.substr(b, i - b));
  }
  return out;
}

std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t b = 0;
  while (b < text.size()) {
    std::size_t e = text.find('\n', b);
    if (e == std::string_view::npos) e = text.size();
    std::string_view line = text.substr(b, e - b);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    b = e + 1;
  }
  return lines;
}

namespace {
// The whole token as one number of type T (a leading '+' allowed); out-of-range
// values are rejected, never saturated.
template <class T>
std::optional<T> parse_whole(std::string_view s) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  T v{};
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return v;
}
}  // namespace

std::optional<std::int64_t> parse_int(std::string_view s) { return parse_whole<std::int64_t>(s); }
std::optional<std::uint64_t> parse_uint(std::string_view s) { return parse_whole<std::uint64_t>(s); }
std::optional<double> parse_double(std::string_view s) { return parse_whole<double>(s); }

bool append_uints(std::string_view s, std::vector<std::uint64_t>& out) {
  const std::size_t before = out.size();
  for (std::string_view tok : split_ws(s)) {
    auto v = parse_uint(tok);
    if (!v) {
      out.resize(before);
      return false;
    }
    out.push_back(*v);
  }
  return true;
}

std::optional<std::vector<double>> parse_doubles(std::string_view s) {
  std::string spaced(s);
  std::replace(spaced.begin(), spaced.end(), ',', ' ');
  std::vector<double> out;
  for (std::string_view tok : split_ws(spaced)) {
    auto v = parse_double(tok);
    if (!v) return std::nullopt;
    out.push_back(*v);
  }
  return out;
}

std::string format_double(double v) {
  char buf[64];
  auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, p) : std::string("nan");
}

std::string format_doubles(std::span<const double> v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) s += ' ';
    s += format_double(v[i]);
  }
  return s;
}

std::string format_dims(const brickfmt::Vec3u& d) {
  return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

std::string clip_text(std::string s) {
  constexpr std::size_t kMaxMetadataText = 4096;
  if (s.size() > kMaxMetadataText) s = s.substr(0, kMaxMetadataText) + "...";
  return s;
}

std::string base_name(const std::string& path) { return std::filesystem::path(path).filename().string(); }

std::string resolve_beside(const std::string& header_path, const std::string& name) {
  const std::filesystem::path p(name);
  if (p.is_absolute()) return name;
  return (std::filesystem::path(header_path).parent_path() / p).string();
}

namespace {
// One parsed %[flags][width]d conversion.
struct IntConversion {
  bool zero = false, left = false, plus = false, space = false;
  std::size_t width = 0;
};

std::string format_int(std::int64_t v, const IntConversion& c) {
  std::string digits = std::to_string(v < 0 ? -static_cast<std::uint64_t>(v) : static_cast<std::uint64_t>(v));
  std::string sign = v < 0 ? "-" : c.plus ? "+" : c.space ? " " : "";
  const std::size_t len = sign.size() + digits.size();
  if (len >= c.width) return sign + digits;
  const std::size_t pad = c.width - len;
  if (c.left) return sign + digits + std::string(pad, ' ');
  if (c.zero) return sign + std::string(pad, '0') + digits;
  return std::string(pad, ' ') + sign + digits;
}
}  // namespace

Result<std::vector<std::string>> expand_file_pattern(const std::string& header_path, std::string_view pattern,
                                                     std::int64_t first, std::int64_t last, std::int64_t step) {
  const std::string where = "'" + header_path + "': data file pattern '" + std::string(pattern) + "': ";
  std::string prefix, suffix;
  IntConversion conv;
  int conversions = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    std::string& dst = conversions ? suffix : prefix;
    if (pattern[i] != '%') {
      dst += pattern[i];
      continue;
    }
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      dst += '%';
      ++i;
      continue;
    }
    if (conversions++) return brickfmt::unsupported(where + "more than one % conversion");
    ++i;
    for (; i < pattern.size() && std::strchr("0-+ ", pattern[i]); ++i) {
      conv.zero |= pattern[i] == '0';
      conv.left |= pattern[i] == '-';
      conv.plus |= pattern[i] == '+';
      conv.space |= pattern[i] == ' ';
    }
    for (; i < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[i])); ++i) {
      conv.width = conv.width * 10 + static_cast<std::size_t>(pattern[i] - '0');
      if (conv.width > 64) return brickfmt::corrupt(where + "field width over 64");
    }
    if (i >= pattern.size() || !std::strchr("diu", pattern[i]))
      return brickfmt::unsupported(where + "only %d, %i and %u conversions are supported");
  }
  if (conversions != 1) return brickfmt::corrupt(where + "needs exactly one %d conversion");
  // Bounded first so that last - first cannot overflow.
  constexpr std::int64_t kLimit = std::int64_t{1} << 40;
  auto beyond = [&](std::int64_t v) { return v < -kLimit || v > kLimit; };  // no std::abs: INT64_MIN
  if (beyond(first) || beyond(last) || beyond(step)) return brickfmt::corrupt(where + "range values beyond +-2^40");
  if (step == 0 || (step > 0 && last < first) || (step < 0 && last > first))
    return brickfmt::corrupt(where + "range " + std::to_string(first) + " to " + std::to_string(last) + " step " +
                             std::to_string(step) + " names no files");
  const std::uint64_t count = static_cast<std::uint64_t>((last - first) / step) + 1;
  if (count > kMaxDataFiles)
    return brickfmt::corrupt(where + "names " + std::to_string(count) + " files, more than the limit " +
                             std::to_string(kMaxDataFiles));
  std::vector<std::string> names;
  names.reserve(count);
  for (std::uint64_t k = 0; k < count; ++k) {
    const std::int64_t i = first + static_cast<std::int64_t>(k) * step;
    names.push_back(resolve_beside(header_path, prefix + format_int(i, conv) + suffix));
  }
  return names;
}

Status check_volume_size(const std::string& path, const brickfmt::Vec3u& dims, std::size_t voxel_bytes) {
  for (std::uint64_t d : dims) {
    if (d == 0 || d > brickfmt::kMaxAxisExtent)
      return brickfmt::corrupt("'" + path + "': dimensions " + format_dims(dims) + ": every extent must be 1.." +
                               std::to_string(brickfmt::kMaxAxisExtent));
  }
  // Each product is checked against the limit before it is formed, so none overflows.
  const std::uint64_t limit = kMaxVolumeBytes / std::max<std::size_t>(voxel_bytes, 1);
  if (dims[0] > limit / dims[1] || dims[0] * dims[1] > limit / dims[2])
    return brickfmt::corrupt("'" + path + "': dimensions " + format_dims(dims) + " of " + std::to_string(voxel_bytes) +
                             "-byte voxels exceed the limit of " + std::to_string(kMaxVolumeBytes) + " bytes");
  return Status::ok();
}

void sanitize_geometry(brickfmt::VolumeDesc& desc) {
  std::string warning;
  for (int a = 0; a < 3; ++a) {
    double& s = desc.spacing[a];
    s = std::fabs(s);
    if (!std::isfinite(s) || s == 0.0) {
      warning += std::string(warning.empty() ? "" : "; ") + "spacing of axis " + "xyz"[a] + " was " + format_double(s) +
                 ", using 1";
      s = 1.0;
    }
    if (!std::isfinite(desc.origin[a])) {
      warning += std::string(warning.empty() ? "" : "; ") + "origin of axis " + "xyz"[a] + " was " +
                 format_double(desc.origin[a]) + ", using 0";
      desc.origin[a] = 0.0;
    }
  }
  if (!warning.empty()) brickfmt::set_metadata(desc.metadata, "spacing_warning", warning);
}

Status apply_header_options(const std::string& path, const ImportOptions& options, brickfmt::VolumeDesc& desc) {
  const std::string where = "'" + path + "': ";
  if (options.dims && *options.dims != desc.dims)
    return brickfmt::invalid_argument(where + "--dims " + format_dims(*options.dims) + " contradicts the header's " +
                                      format_dims(desc.dims) +
                                      " (drop --dims, or give --format raw to ignore the header)");
  if (options.type && *options.type != desc.type)
    return brickfmt::invalid_argument(where + "--type " + voxel_type_name(*options.type) +
                                      " contradicts the header's " + voxel_type_name(desc.type));
  if (options.components && *options.components != desc.components)
    return brickfmt::invalid_argument(where + "--components " + std::to_string(*options.components) +
                                      " contradicts the header's " + std::to_string(desc.components));
  if (options.spacing) {
    for (double s : *options.spacing) {
      if (!std::isfinite(s) || s <= 0)
        return brickfmt::invalid_argument(where + "--spacing values must be finite and > 0");
    }
    brickfmt::set_metadata(desc.metadata, "header_spacing", format_doubles(desc.spacing));
    desc.spacing = *options.spacing;
  }
  return Status::ok();
}

Status check_slab_request(const brickfmt::VolumeDesc& desc, std::uint64_t z0, std::uint64_t nz, std::size_t out_bytes) {
  if (z0 > desc.dims[2] || nz > desc.dims[2] - z0)
    return brickfmt::invalid_argument("slab z " + std::to_string(z0) + " + " + std::to_string(nz) +
                                      " lies outside the volume's " + std::to_string(desc.dims[2]) + " slices");
  const std::uint64_t want = desc.dims[0] * desc.dims[1] * nz * desc.voxel_bytes();
  if (out_bytes != want)
    return brickfmt::invalid_argument("slab buffer is " + std::to_string(out_bytes) + " bytes; " +
                                      std::to_string(want) + " needed");
  return Status::ok();
}

std::string format_direction(const std::array<std::array<double, 3>, 3>& rows) {
  std::vector<double> flat;
  for (const auto& r : rows) {
    const double n = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    for (double v : r) flat.push_back(n > 0 && std::isfinite(n) ? v / n : v);
  }
  return format_doubles(flat);
}

namespace {
template <class U, U (*Swap)(U)>
void swap_each(std::byte* p, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i, p += sizeof(U)) {
    U v;
    std::memcpy(&v, p, sizeof v);
    v = Swap(v);
    std::memcpy(p, &v, sizeof v);
  }
}
std::uint16_t bswap16(std::uint16_t v) { return __builtin_bswap16(v); }
std::uint32_t bswap32(std::uint32_t v) { return __builtin_bswap32(v); }
std::uint64_t bswap64(std::uint64_t v) { return __builtin_bswap64(v); }
}  // namespace

void swap_bytes(std::span<std::byte> data, std::size_t elem_size) {
  std::byte* p = data.data();
  const std::size_t n = data.size() / elem_size;
  if (elem_size == 2) return swap_each<std::uint16_t, bswap16>(p, n);
  if (elem_size == 4) return swap_each<std::uint32_t, bswap32>(p, n);
  if (elem_size == 8) return swap_each<std::uint64_t, bswap64>(p, n);
  for (std::size_t i = 0; i < n; ++i, p += elem_size) std::reverse(p, p + elem_size);
}

}  // namespace brickconv::detail
