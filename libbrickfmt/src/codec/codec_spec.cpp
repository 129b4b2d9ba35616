// Codec names, levels and the "name[:level]" text form used by options and tools.
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>

#include "brickfmt/codec.hpp"
#include "codec/codec.hpp"
#include "core/api_errors.hpp"

namespace brickfmt {
namespace {

constexpr const char* kAcceptedForms =
    "expected one of: none, lz4, lz4hc[:1..12], zstd[:-7..-1 | 1..22], bzip2[:1..9], zfp:accuracy=TOL (lossy, float "
    "data, "
    "TOL > 0)";

// Inclusive level range for a codec; levels outside it (and 0 in text) are rejected.
bool level_in_range(CodecId id, int level) {
  switch (id) {
    case CodecId::kNone:
      return false;
    case CodecId::kLz4:
      return level == 1;  // only acceleration 1 is exposed
    case CodecId::kLz4hc:
      return level >= 1 && level <= 12;
    case CodecId::kZstd:
      return (level >= -7 && level <= -1) || (level >= 1 && level <= 22);
    case CodecId::kBzip2:
      return level >= 1 && level <= 9;
    case CodecId::kZfp:
      return false;  // zfp takes a tolerance, not a level
  }
  return false;
}

bool accuracy_ok(double tol) { return std::isfinite(tol) && tol > 0; }

Status bad_spec(std::string_view text, std::string_view why) {
  return invalid_argument("invalid codec \"" + std::string(text) + "\"" +
                          (why.empty() ? std::string() : " (" + std::string(why) + ")") + ": " + kAcceptedForms);
}

}  // namespace

const char* codec_name(CodecId id) {
  switch (id) {
    case CodecId::kNone:
      return "none";
    case CodecId::kLz4:
      return "lz4";
    case CodecId::kLz4hc:
      return "lz4hc";
    case CodecId::kZstd:
      return "zstd";
    case CodecId::kBzip2:
      return "bzip2";
    case CodecId::kZfp:
      return "zfp";
  }
  return "unknown";
}

bool codec_id_from_u8(std::uint8_t id, CodecId* out) {
  if (id > static_cast<std::uint8_t>(CodecId::kZfp)) return false;
  *out = static_cast<CodecId>(id);
  return true;
}

int default_codec_level(CodecId id) {
  switch (id) {
    case CodecId::kNone:
      return 0;
    case CodecId::kLz4:
      return 1;
    case CodecId::kLz4hc:
      return 9;
    case CodecId::kZstd:
      return 3;
    case CodecId::kBzip2:
      return 9;
    case CodecId::kZfp:
      return 0;
  }
  return 0;
}

bool codec_is_lossy(CodecId id) { return id == CodecId::kZfp; }

Result<CodecSpec> parse_codec_spec(std::string_view text) try {
  const std::size_t colon = text.find(':');
  const std::string_view name = text.substr(0, colon);
  CodecSpec spec;
  bool found = false;
  for (std::uint8_t i = 0; i <= static_cast<std::uint8_t>(CodecId::kZfp); ++i) {
    if (name == codec_name(static_cast<CodecId>(i))) {
      spec.id = static_cast<CodecId>(i);
      found = true;
    }
  }
  if (!found) return bad_spec(text, "unknown codec name");
  spec.level = default_codec_level(spec.id);
  if (spec.id == CodecId::kZfp) {
    // zfp:accuracy=TOL (the only mode: fixed accuracy, an absolute error bound).
    constexpr std::string_view kKey = "accuracy=";
    if (colon == std::string_view::npos) return bad_spec(text, "zfp needs accuracy=TOL");
    const std::string_view arg = text.substr(colon + 1);
    if (arg.substr(0, kKey.size()) != kKey) return bad_spec(text, "zfp takes accuracy=TOL");
    const std::string_view num = arg.substr(kKey.size());
    double tol = 0;
    const char* end = num.data() + num.size();
    const auto [ptr, ec] = std::from_chars(num.data(), end, tol);
    if (num.empty() || ec != std::errc() || ptr != end) return bad_spec(text, "the tolerance is not a number");
    if (!accuracy_ok(tol)) return bad_spec(text, "the tolerance must be finite and > 0");
    spec.accuracy = tol;
    return spec;
  }
  if (colon == std::string_view::npos) return spec;

  if (spec.id == CodecId::kNone) return bad_spec(text, "none takes no level");
  const std::string_view digits = text.substr(colon + 1);
  int level = 0;
  const char* end = digits.data() + digits.size();
  const auto [ptr, ec] = std::from_chars(digits.data(), end, level);
  if (digits.empty() || ec != std::errc() || ptr != end) return bad_spec(text, "level is not an integer");
  if (!level_in_range(spec.id, level)) return bad_spec(text, "level out of range");
  spec.level = level;
  return spec;
} catch (...) {
  return detail::status_from_exception("parse_codec_spec");
}

std::string to_string(const CodecSpec& spec) {
  // none and lz4 have no user-visible level, so their canonical form is the bare name.
  if (spec.id == CodecId::kNone || spec.id == CodecId::kLz4) return codec_name(spec.id);
  if (spec.id == CodecId::kZfp) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, spec.accuracy);  // shortest round-trip form
    return "zfp:accuracy=" + std::string(buf, r.ptr);
  }
  const int level = spec.level == 0 ? default_codec_level(spec.id) : spec.level;
  return std::string(codec_name(spec.id)) + ":" + std::to_string(level);
}

}  // namespace brickfmt

namespace brickfmt::detail {

Result<int> resolve_codec_level(const CodecSpec& spec) {
  std::uint8_t raw = static_cast<std::uint8_t>(spec.id);
  CodecId id;
  if (!codec_id_from_u8(raw, &id)) return invalid_argument("unknown codec id " + std::to_string(raw));
  if (spec.id == CodecId::kZfp) {
    if (!accuracy_ok(spec.accuracy)) {
      return invalid_argument("zfp: the accuracy (tolerance) must be finite and > 0, got " +
                              std::to_string(spec.accuracy));
    }
    return 0;
  }
  if (spec.level == 0 || spec.id == CodecId::kNone) return default_codec_level(spec.id);
  if (!level_in_range(spec.id, spec.level)) {
    return invalid_argument("codec level " + std::to_string(spec.level) + " is out of range for " +
                            codec_name(spec.id) + ": " + kAcceptedForms);
  }
  return spec.level;
}

}  // namespace brickfmt::detail
