// The series manifest (spec/SERIES.md): JSON read with every field checked, and written.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#include "brickfmt/series.hpp"
#include "stream/json_text.hpp"

#define XXH_INLINE_ALL
#include <xxhash.h>

namespace brickfmt {
namespace {

constexpr const char* kFormatName = "brickfmt-series";
constexpr std::uint64_t kMaxManifestBytes = 256ull << 20;
constexpr std::size_t kMaxSteps = 10'000'000;

using detail::json_number;
using detail::json_string;
using detail::JsonValue;

Status field_error(const std::string& path, const std::string& what) {
  return corrupt(path + ": not a valid series manifest: " + what);
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

bool parse_hex64(const std::string& s, std::uint64_t* out) {
  if (s.size() != 16 || s.find_first_not_of("0123456789abcdef") != std::string::npos) return false;
  *out = std::strtoull(s.c_str(), nullptr, 16);
  return true;
}

// Reads a whole file, handing each piece to `piece(data, bytes)` (which may stop it with an
// error). Errors: kIo, the piece's.
template <class Piece>
Status read_whole_file(const std::string& path, std::size_t buffer_bytes, Piece piece) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return io_error(path + ": cannot open: " + std::strerror(errno));
  std::vector<char> buf(buffer_bytes);
  Status status;
  for (;;) {
    const ssize_t n = ::read(fd, buf.data(), buf.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      status = io_error(path + ": cannot read: " + std::strerror(errno));
      break;
    }
    if (n == 0) break;
    status = piece(buf.data(), static_cast<std::size_t>(n));
    if (!status) break;
  }
  ::close(fd);
  return status;
}

// A small file, whole. Errors: kIo; kCorrupt above `limit`.
Result<std::string> read_small_file(const std::string& path, std::uint64_t limit) {
  std::string text;
  BRICKFMT_RETURN_IF_ERROR(read_whole_file(path, 1 << 16, [&](const char* data, std::size_t n) {
    text.append(data, n);
    if (text.size() <= limit) return Status::ok();
    return corrupt(path + ": larger than " + std::to_string(limit >> 20) + " MiB: not a series manifest");
  }));
  return text;
}

// Three numbers of an array member (integers ≥ 1 or finite doubles).
bool get_dims(const JsonValue& j, const char* key, Vec3u* out) {
  const JsonValue* a = j.find(key);
  if (!a || a->kind != JsonValue::Kind::kArray || a->items.size() != 3) return false;
  for (int i = 0; i < 3; ++i) {
    auto v = a->items[static_cast<std::size_t>(i)].as_uint64();
    if (!v) return false;
    (*out)[i] = *v;
  }
  return true;
}

bool get_vec3(const JsonValue& j, const char* key, Vec3d* out) {
  const JsonValue* a = j.find(key);
  if (!a || a->kind != JsonValue::Kind::kArray || a->items.size() != 3) return false;
  for (int i = 0; i < 3; ++i) {
    auto v = a->items[static_cast<std::size_t>(i)].as_double();
    if (!v) return false;
    (*out)[i] = *v;
  }
  return true;
}

}  // namespace

Result<SeriesManifest> parse_series_manifest(const std::string& text, const std::string& path) {
  auto parsed = detail::parse_json(text);
  if (!parsed) return field_error(path, parsed.status().message());
  const JsonValue& j = *parsed;
  if (j.kind != JsonValue::Kind::kObject) return field_error(path, "the top level is not a JSON object");
  const JsonValue* format = j.find("format");
  if (!format || !format->as_string() || *format->as_string() != kFormatName) {
    return field_error(path, std::string("\"format\" is not \"") + kFormatName + "\"");
  }
  SeriesManifest m;
  m.path = path;
  const JsonValue* version = j.find("version");
  if (!version || version->kind != JsonValue::Kind::kArray || version->items.size() != 2 ||
      !version->items[0].as_uint64() || !version->items[1].as_uint64() || *version->items[0].as_uint64() > 0xffff ||
      *version->items[1].as_uint64() > 0xffff) {
    return field_error(path, "\"version\" is not [major, minor]");
  }
  m.version_major = static_cast<std::uint32_t>(*version->items[0].as_uint64());
  m.version_minor = static_cast<std::uint32_t>(*version->items[1].as_uint64());
  if (m.version_major != kSeriesVersionMajor) {
    return unsupported(path + ": series manifest version " + std::to_string(m.version_major) + "." +
                       std::to_string(m.version_minor) + "; this library reads version " +
                       std::to_string(kSeriesVersionMajor) + ".x");
  }
  for (auto [key, out] : {std::pair{"writer", &m.writer}, {"pattern", &m.pattern}, {"settings", &m.settings}}) {
    const JsonValue* v = j.find(key);
    if (!v) continue;  // informative fields may be absent
    if (!v->as_string()) return field_error(path, std::string("\"") + key + "\" is not a string");
    *out = *v->as_string();
  }
  const JsonValue* vol = j.find("volume");
  if (!vol || vol->kind != JsonValue::Kind::kObject) return field_error(path, "\"volume\" is missing");
  const JsonValue* type = vol->find("type");
  const JsonValue* components = vol->find("components");
  if (!get_dims(*vol, "dims", &m.volume.dims) || !type || !type->as_string() || !components ||
      !components->as_uint64() || !get_vec3(*vol, "spacing", &m.volume.spacing) ||
      !get_vec3(*vol, "origin", &m.volume.origin)) {
    return field_error(path, "\"volume\" needs dims [3 integers], type, components, spacing and origin [3 numbers]");
  }
  auto vt = parse_voxel_type(*type->as_string());
  if (!vt) return field_error(path, "volume type '" + *type->as_string() + "' is unknown");
  m.volume.type = *vt;
  if (*components->as_uint64() < 1 || *components->as_uint64() > 4) return field_error(path, "components must be 1..4");
  m.volume.components = static_cast<std::uint32_t>(*components->as_uint64());
  const JsonValue* steps = j.find("steps");
  if (!steps || steps->kind != JsonValue::Kind::kArray) return field_error(path, "\"steps\" is not an array");
  if (steps->items.size() > kMaxSteps) return field_error(path, "more than 10 million steps");
  m.steps.reserve(steps->items.size());
  for (std::size_t i = 0; i < steps->items.size(); ++i) {
    const JsonValue& e = steps->items[i];
    const std::string where = "steps[" + std::to_string(i) + "]";
    const JsonValue *step = e.find("step"), *time = e.find("time"), *file = e.find("file"), *bytes = e.find("bytes"),
                    *xxh3 = e.find("xxh3");
    SeriesStep s;
    if (e.kind != JsonValue::Kind::kObject || !step || !step->as_int64() || !time || !time->as_double() || !bytes ||
        !bytes->as_uint64() || !file || !file->as_string() || !xxh3 || !xxh3->as_string() ||
        !parse_hex64(*xxh3->as_string(), &s.file_xxh3)) {
      return field_error(path, where +
                                   " needs step (integer), time (finite number), file (string), bytes (integer) and "
                                   "xxh3 (16 lower-case hex digits)");
    }
    s.step = *step->as_int64();
    s.time = *time->as_double();
    s.file_bytes = *bytes->as_uint64();
    s.file = *file->as_string();
    if (s.file.empty() || s.file.find('\0') != std::string::npos) return field_error(path, where + ": empty file");
    if (!m.steps.empty() && s.step <= m.steps.back().step) {
      return field_error(path, where + ": step " + std::to_string(s.step) + " does not follow step " +
                                   std::to_string(m.steps.back().step) + " (steps must increase)");
    }
    m.steps.push_back(std::move(s));
  }
  return m;
}

Result<SeriesManifest> read_series_manifest(const std::string& path) {
  BRICKFMT_ASSIGN_OR_RETURN(std::string text, read_small_file(path, kMaxManifestBytes));
  return parse_series_manifest(text, path);
}

std::string encode_series_manifest(const SeriesManifest& m) {
  // Fields in the spec's order, one step per line: for people reading it as much as for programs.
  const auto& v = m.volume;
  auto vec3 = [](const auto& a, auto number) {
    return "[" + number(a[0]) + ", " + number(a[1]) + ", " + number(a[2]) + "]";
  };
  auto integer = [](std::uint64_t x) { return std::to_string(x); };
  std::string out = "{\n";
  out += " \"format\": " + json_string(kFormatName) + ",\n";
  out += " \"version\": [" + std::to_string(m.version_major) + ", " + std::to_string(m.version_minor) + "],\n";
  out += " \"writer\": " + json_string(m.writer) + ",\n";
  out += " \"pattern\": " + json_string(m.pattern) + ",\n";
  out += " \"volume\": {\"dims\": " + vec3(v.dims, integer) + ", \"type\": " + json_string(voxel_type_name(v.type)) +
         ", \"components\": " + std::to_string(v.components) + ", \"spacing\": " + vec3(v.spacing, json_number) +
         ", \"origin\": " + vec3(v.origin, json_number) + "},\n";
  out += " \"settings\": " + json_string(m.settings) + ",\n";
  out += " \"steps\": [";
  for (std::size_t i = 0; i < m.steps.size(); ++i) {
    const SeriesStep& s = m.steps[i];
    out += std::string(i ? "," : "") + "\n  {\"step\": " + std::to_string(s.step) +
           ", \"time\": " + json_number(s.time) + ", \"file\": " + json_string(s.file) +
           ", \"bytes\": " + std::to_string(s.file_bytes) + ", \"xxh3\": " + json_string(hex64(s.file_xxh3)) + "}";
  }
  out += m.steps.empty() ? "]\n}\n" : "\n ]\n}\n";
  return out;
}

bool is_series_manifest(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  char buf[512];
  const ssize_t n = ::read(fd, buf, sizeof buf);
  ::close(fd);
  if (n <= 0) return false;
  const std::string head(buf, static_cast<std::size_t>(n));
  const std::size_t first = head.find_first_not_of(" \t\r\n");
  return first != std::string::npos && head[first] == '{' && head.find(kFormatName) != std::string::npos;
}

const SeriesStep* find_series_step(const SeriesManifest& m, std::int64_t step) {
  auto it = std::lower_bound(m.steps.begin(), m.steps.end(), step,
                             [](const SeriesStep& s, std::int64_t k) { return s.step < k; });
  return it != m.steps.end() && it->step == step ? &*it : nullptr;
}

std::string series_step_path(const SeriesManifest& m, const SeriesStep& step) {
  const std::filesystem::path file(step.file);
  if (file.is_absolute()) return step.file;
  return (std::filesystem::path(m.path).parent_path() / file).lexically_normal().string();
}

Result<std::uint64_t> checksum_whole_file(const std::string& path, std::uint64_t* bytes) {
  XXH3_state_t state;
  XXH3_64bits_reset(&state);
  std::uint64_t total = 0;
  BRICKFMT_RETURN_IF_ERROR(read_whole_file(path, std::size_t{4} << 20, [&](const char* data, std::size_t n) {
    XXH3_64bits_update(&state, data, n);
    total += n;
    return Status::ok();
  }));
  if (bytes) *bytes = total;
  return static_cast<std::uint64_t>(XXH3_64bits_digest(&state));
}

Status verify_series_step(const SeriesManifest& m, const SeriesStep& step) {
  const std::string path = series_step_path(m, step);
  std::uint64_t bytes = 0;
  BRICKFMT_ASSIGN_OR_RETURN(std::uint64_t sum, checksum_whole_file(path, &bytes));
  if (bytes != step.file_bytes || sum != step.file_xxh3) {
    return corrupt(path + ": step " + std::to_string(step.step) + " is " + std::to_string(bytes) +
                   " bytes with XXH3-64 " + hex64(sum) + "; the manifest says " + std::to_string(step.file_bytes) +
                   " bytes, " + hex64(step.file_xxh3));
  }
  return Status::ok();
}

}  // namespace brickfmt
