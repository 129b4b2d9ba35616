#include "capture_config.hpp"

#include <fnmatch.h>

#include <filesystem>

#include "brickfmt/value_text.hpp"

namespace brickcapture {

namespace {

brickfmt::Status bad(const std::string& key, const std::string& value, const std::string& want) {
  return brickfmt::invalid_argument("BRICK_CAPTURE " + key + "='" + value + "': " + want);
}

}  // namespace

std::string CaptureConfig::stream_option_list() const {
  std::string out;
  for (const auto& [k, v] : stream_options) out += k + "=" + v + ";";
  return out;
}

brickfmt::Result<CaptureConfig> parse_capture_config(const std::string& text) {
  CaptureConfig c;
  bool threads = false, dims = false;
  auto items = brickfmt::parse_key_value_list(text, "BRICK_CAPTURE");
  if (!items) return items.status();
  for (const auto& [key, value] : *items) {
    if (key == "pattern") {
      if (value.empty()) return bad(key, value, "want a file name pattern such as out_*.raw");
      c.pattern = value;
    } else if (key == "dims") {
      auto d = brickfmt::parse_vec3u_text(value, false);
      if (!d || (*d)[0] == 0 || (*d)[1] == 0 || (*d)[2] == 0) return bad(key, value, "want X,Y,Z voxels, each >= 1");
      c.dims = *d;
      dims = true;
    } else if (key == "type") {
      auto t = brickfmt::parse_voxel_type(value);
      if (!t) return bad(key, value, "want u8 i8 u16 i16 u32 i32 u64 i64 f32 f64");
      c.type = *t;
      c.type_set = true;
    } else if (key == "components") {
      auto n = brickfmt::parse_decimal(value, 4);
      if (!n || *n == 0) return bad(key, value, "want 1..4");
      c.components = static_cast<std::uint32_t>(*n);
    } else if (key == "spacing" || key == "origin") {
      auto v = brickfmt::parse_vec3d_text(value, key == "spacing");
      if (!v) return bad(key, value, "want X,Y,Z numbers");
      (key == "spacing" ? c.spacing : c.origin) = *v;
    } else if (key == "offset") {
      auto n = brickfmt::parse_byte_size(value);
      if (!n) return bad(key, value, "want the header's size in bytes");
      c.offset = *n;
    } else if (key == "passthrough" || key == "verbose") {
      if (value != "0" && value != "1") return bad(key, value, "want 0 or 1");
      (key == "passthrough" ? c.passthrough : c.verbose) = value == "1";
    } else if (key == "dir" || key == "series" || key == "log") {
      if (value.empty()) return bad(key, value, "want a path");
      (key == "dir" ? c.dir : key == "series" ? c.series : c.log) = value;
    } else if (key == "reorder") {
      auto n = brickfmt::parse_byte_size(value);
      if (!n) return bad(key, value, "want a size such as 64MiB (0: refuse any out-of-order write)");
      c.reorder = *n;
    } else if (key == "manifest" || key == "writer") {
      return bad(key, value, key == "manifest" ? "the capture names it series=" : "the capture sets it");
    } else {
      threads |= key == "threads";
      c.stream_options.emplace_back(key, value);  // checked by the library's parser
    }
  }
  if (c.pattern.empty()) return brickfmt::invalid_argument("BRICK_CAPTURE needs pattern= (e.g. pattern=out_*.raw)");
  if (!dims) return brickfmt::invalid_argument("BRICK_CAPTURE needs dims=X,Y,Z");
  if (!c.type_set) return brickfmt::invalid_argument("BRICK_CAPTURE needs type= (u8 ... f64)");
  std::uint64_t bytes = brickfmt::voxel_type_size(c.type) * c.components;
  if (__builtin_mul_overflow(bytes, c.dims[0], &bytes) || __builtin_mul_overflow(bytes, c.dims[1], &bytes) ||
      __builtin_mul_overflow(bytes, c.dims[2], &bytes)) {
    return brickfmt::invalid_argument("BRICK_CAPTURE dims: the volume is larger than 2^64 bytes");
  }
  if (!threads) c.stream_options.emplace_back("threads", "1");  // one helper thread by default
  return c;
}

bool matches_pattern(const CaptureConfig& c, const std::string& path, const std::string& cwd) {
  const std::filesystem::path p(path);
  if (c.pattern.find('/') == std::string::npos) {
    return ::fnmatch(c.pattern.c_str(), p.filename().c_str(), FNM_PERIOD) == 0;
  }
  const std::filesystem::path full = (p.is_absolute() ? p : std::filesystem::path(cwd) / p).lexically_normal();
  const std::filesystem::path pat(c.pattern);
  const std::filesystem::path full_pattern =
      (pat.is_absolute() ? pat : std::filesystem::path(cwd) / pat).lexically_normal();
  return ::fnmatch(full_pattern.c_str(), full.c_str(), FNM_PATHNAME | FNM_PERIOD) == 0;
}

std::int64_t step_index_from_name(const std::string& path) {
  const std::string stem = std::filesystem::path(path).stem().string();
  std::size_t end = stem.find_last_of("0123456789");
  if (end == std::string::npos) return -1;
  std::size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
  auto v = brickfmt::parse_decimal(std::string_view(stem).substr(begin, end + 1 - begin),
                                   static_cast<std::uint64_t>(INT64_MAX));
  return v ? static_cast<std::int64_t>(*v) : -1;
}

std::string brick_path_for(const CaptureConfig& c, const std::string& raw_path) {
  const std::filesystem::path raw(raw_path);
  const std::filesystem::path dir = c.dir.empty() ? raw.parent_path() : std::filesystem::path(c.dir);
  return (dir / (raw.stem().string() + ".brick")).string();
}

std::string default_series_path(const CaptureConfig& c, const std::string& first_raw_dir) {
  const std::filesystem::path pat(c.pattern);
  std::string stem = pat.filename().string();
  stem = stem.substr(0, stem.find_first_of("*?["));
  const std::size_t dot = stem.find('.');
  if (dot != std::string::npos) stem = stem.substr(0, dot);
  while (!stem.empty() && (stem.back() == '_' || stem.back() == '-' || stem.back() == '.')) stem.pop_back();
  if (stem.empty()) stem = "capture";
  const std::filesystem::path dir = c.dir.empty() ? std::filesystem::path(first_raw_dir) : std::filesystem::path(c.dir);
  return (dir / (stem + ".series.json")).string();
}

}  // namespace brickcapture
