// The series manifest (spec/SERIES.md): JSON read with every field checked, and written.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "brickfmt/series.hpp"

#define XXH_INLINE_ALL
#include <xxhash.h>

namespace brickfmt {
namespace {

constexpr const char* kFormatName = "brickfmt-series";
constexpr std::uint64_t kMaxManifestBytes = 256ull << 20;
constexpr std::size_t kMaxSteps = 10'000'000;

using nlohmann::json;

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

template <class T>
bool get_number(const json& j, const char* key, T* out) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return false;
  if constexpr (std::is_floating_point_v<T>) {
    *out = it->template get<T>();
    return std::isfinite(*out);
  } else if constexpr (std::is_signed_v<T>) {
    if (!it->is_number_integer()) return false;
    *out = it->template get<T>();
    return true;
  } else {
    if (!it->is_number_unsigned() && !(it->is_number_integer() && it->template get<std::int64_t>() >= 0)) return false;
    *out = it->template get<T>();
    return true;
  }
}

bool get_vec3(const json& j, const char* key, auto* out) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_array() || it->size() != 3) return false;
  for (int a = 0; a < 3; ++a) {
    const json& v = (*it)[static_cast<std::size_t>(a)];
    using E = std::remove_reference_t<decltype((*out)[0])>;
    if constexpr (std::is_floating_point_v<E>) {
      if (!v.is_number()) return false;
      (*out)[a] = v.get<double>();
      if (!std::isfinite((*out)[a])) return false;
    } else {
      if (!v.is_number_unsigned()) return false;
      (*out)[a] = v.get<std::uint64_t>();
    }
  }
  return true;
}

}  // namespace

Result<SeriesManifest> parse_series_manifest(const std::string& text, const std::string& path) {
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return field_error(path, "the JSON does not parse");
  if (!j.is_object()) return field_error(path, "the top level is not a JSON object");
  if (!j.contains("format") || !j["format"].is_string() || j["format"].get<std::string>() != kFormatName) {
    return field_error(path, std::string("\"format\" is not \"") + kFormatName + "\"");
  }
  SeriesManifest m;
  m.path = path;
  const json& version = j.value("version", json());
  if (!version.is_array() || version.size() != 2 || !version[0].is_number_unsigned() ||
      !version[1].is_number_unsigned()) {
    return field_error(path, "\"version\" is not [major, minor]");
  }
  m.version_major = version[0].get<std::uint32_t>();
  m.version_minor = version[1].get<std::uint32_t>();
  if (m.version_major != kSeriesVersionMajor) {
    return unsupported(path + ": series manifest version " + std::to_string(m.version_major) + "." +
                       std::to_string(m.version_minor) + "; this library reads version " +
                       std::to_string(kSeriesVersionMajor) + ".x");
  }
  for (auto [key, out] : {std::pair{"writer", &m.writer}, {"pattern", &m.pattern}, {"settings", &m.settings}}) {
    auto it = j.find(key);
    if (it == j.end()) continue;  // informative fields may be absent
    if (!it->is_string()) return field_error(path, std::string("\"") + key + "\" is not a string");
    *out = it->get<std::string>();
  }
  auto vol = j.find("volume");
  if (vol == j.end() || !vol->is_object()) return field_error(path, "\"volume\" is missing");
  std::string type;
  if (!get_vec3(*vol, "dims", &m.volume.dims) || !vol->contains("type") || !(*vol)["type"].is_string() ||
      !get_number(*vol, "components", &m.volume.components) || !get_vec3(*vol, "spacing", &m.volume.spacing) ||
      !get_vec3(*vol, "origin", &m.volume.origin)) {
    return field_error(path, "\"volume\" needs dims [3 integers], type, components, spacing and origin [3 numbers]");
  }
  auto vt = parse_voxel_type((*vol)["type"].get<std::string>());
  if (!vt) return field_error(path, "volume type '" + (*vol)["type"].get<std::string>() + "' is unknown");
  m.volume.type = *vt;
  if (m.volume.components < 1 || m.volume.components > 4) return field_error(path, "components must be 1..4");
  auto steps = j.find("steps");
  if (steps == j.end() || !steps->is_array()) return field_error(path, "\"steps\" is not an array");
  if (steps->size() > kMaxSteps) return field_error(path, "more than 10 million steps");
  m.steps.reserve(steps->size());
  for (std::size_t i = 0; i < steps->size(); ++i) {
    const json& e = (*steps)[i];
    SeriesStep s;
    const std::string where = "steps[" + std::to_string(i) + "]";
    if (!e.is_object() || !get_number(e, "step", &s.step) || !get_number(e, "time", &s.time) ||
        !get_number(e, "bytes", &s.file_bytes) || !e.contains("file") || !e["file"].is_string() ||
        !e.contains("xxh3") || !e["xxh3"].is_string() || !parse_hex64(e["xxh3"].get<std::string>(), &s.file_xxh3)) {
      return field_error(path, where +
                                   " needs step (integer), time (finite number), file (string), bytes (integer) and "
                                   "xxh3 (16 lower-case hex digits)");
    }
    s.file = e["file"].get<std::string>();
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
  using ordered = nlohmann::ordered_json;  // fields in the spec's order, for people reading it
  ordered j;
  j["format"] = kFormatName;
  j["version"] = {m.version_major, m.version_minor};
  j["writer"] = m.writer;
  j["pattern"] = m.pattern;
  j["volume"] = {{"dims", {m.volume.dims[0], m.volume.dims[1], m.volume.dims[2]}},
                 {"type", voxel_type_name(m.volume.type)},
                 {"components", m.volume.components},
                 {"spacing", {m.volume.spacing[0], m.volume.spacing[1], m.volume.spacing[2]}},
                 {"origin", {m.volume.origin[0], m.volume.origin[1], m.volume.origin[2]}}};
  j["settings"] = m.settings;
  ordered steps = ordered::array();
  for (const SeriesStep& s : m.steps) {
    steps.push_back(
        {{"step", s.step}, {"time", s.time}, {"file", s.file}, {"bytes", s.file_bytes}, {"xxh3", hex64(s.file_xxh3)}});
  }
  j["steps"] = std::move(steps);
  return j.dump(1, ' ', false, ordered::error_handler_t::replace) + "\n";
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
