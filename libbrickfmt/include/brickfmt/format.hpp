// What a .brick file holds, as plain values: the file description (volume,
// bricking, levels), brick records and per-level histograms. spec/FORMAT.md
// describes the bytes; these are the parsed forms the Reader hands out.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "brickfmt/codec.hpp"
#include "brickfmt/export.hpp"
#include "brickfmt/geometry.hpp"
#include "brickfmt/layout.hpp"
#include "brickfmt/types.hpp"

namespace brickfmt {

// The format version this library writes. A reader rejects an unknown major
// version and accepts any minor version of a major it knows.
inline constexpr std::uint16_t kFormatVersionMajor = 1;
// 1.1: index extension sections (sub-brick statistics); 1.2: lossy codecs (zfp, quantisation).
inline constexpr std::uint16_t kFormatVersionMinor = 2;

// How coarse levels are made (the downsampling filter; "filter" alone means a codec
// chain's filters). Pinned numeric IDs, written into files.
enum class DownsampleFilter : std::uint8_t {
  kMean = 0,
  kMedian = 1,
  kMin = 2,
  kMax = 3,
  kMode = 4,
  kNearest = 5,
};
BRICKFMT_API const char* downsample_filter_name(DownsampleFilter f);
BRICKFMT_API std::optional<DownsampleFilter> parse_downsample_filter(std::string_view name);

// How a lossy file was coded and the error it really has (format 1.2, index section 2).
// Errors are absolute, |decoded − lossless| over every voxel of every stored box
// (ghosts included), against the lossless values of that level (level 0: the input;
// coarse levels: the lossless cascade's result, each level coded on its own).
enum class LossyMethod : std::uint8_t { kZfpAccuracy = 1, kQuantize = 2 };
struct LossyInfo {
  LossyMethod method = LossyMethod::kZfpAccuracy;
  std::uint8_t bits = 0;                    // kQuantize: 8 or 16; kZfpAccuracy: 0
  double nominal_bound = 0;                 // zfp: the tolerance asked for; quantize: the largest scale/2 of any brick
  double max_abs_error = 0;                 // the largest error of any voxel in the file: a true bound (measured)
  std::uint64_t lossy_bricks = 0;           // bricks stored lossily (the others are exact)
  std::vector<double> level_max_abs_error;  // per level, the same maximum
};
BRICKFMT_API const char* lossy_method_name(LossyMethod m);

struct FileDescription {
  std::uint16_t version_major = kFormatVersionMajor;
  std::uint16_t version_minor = kFormatVersionMinor;
  VolumeDesc volume;
  Vec3u brick_inner{64, 64, 64};
  std::uint32_t ghost = 1;
  Layout layout = Layout::kHilbert;
  std::uint64_t layout_seed = 0;
  DownsampleFilter downsample = DownsampleFilter::kMean;
  CodecSpec codec;  // as requested; each brick records what it really used (zfp: accuracy from `lossy`)
  std::vector<LevelGeometry> levels;
  std::optional<LossyInfo> lossy;  // set when the file was written with a lossy option (format ≥ 1.2)
};

// Brick record flags. Bits 1..7 are reserved: a reader rejects them.
enum BrickFlags : std::uint8_t { kBrickConstant = 1u << 0 };

// One scalar in the voxel's own type, kept as its 8 little-endian bytes
// (narrower types use the low bytes; the rest are zero). Exact for every type,
// including int64/uint64 extremes and float NaN payloads.
struct ScalarBits {
  std::array<std::uint8_t, 8> bytes{};
  template <class T>
  T as() const {
    T v;
    std::memcpy(&v, bytes.data(), sizeof(T));
    return v;
  }
  template <class T>
  static ScalarBits of(T v) {
    ScalarBits s;
    std::memcpy(s.bytes.data(), &v, sizeof(T));
    return s;
  }
  bool operator==(const ScalarBits&) const = default;
};

// The value as a double (rounded for 64-bit integers beyond 2^53).
BRICKFMT_API double scalar_to_double(VoxelType type, const ScalarBits& s);
// Exact decimal text: integers in full, floats with round-trip precision,
// "nan", "inf", "-inf" for the specials.
BRICKFMT_API std::string scalar_to_string(VoxelType type, const ScalarBits& s);

struct BrickRecord {
  std::uint64_t offset = 0;        // absolute byte offset of the stored bytes (0 if none)
  std::uint64_t stored_bytes = 0;  // 0 for constant bricks
  std::uint64_t checksum = 0;      // XXH3-64 (seed 0) of the stored bytes
  CodecId codec = CodecId::kNone;
  std::int8_t codec_level = 0;
  std::uint8_t filters = 0;  // FilterBits
  std::uint8_t flags = 0;    // BrickFlags
  // Per component, over the whole stored box (inner voxels and ghosts). NaNs are
  // ignored; a brick of only NaNs has min = max = its first NaN.
  std::array<ScalarBits, 4> min{};
  std::array<ScalarBits, 4> max{};

  bool is_constant() const { return (flags & kBrickConstant) != 0; }
};

// Per-component min/max of one brick, in the voxel's own type.
struct BrickMinMax {
  std::array<ScalarBits, 4> min{};
  std::array<ScalarBits, 4> max{};
};

// The min/max records a native conversion with another brick inner size and
// ghost width would hold, stored at conversion so that a rebricked view knows
// its small bricks' statistics without decoding (format 1.1, index section 1).
struct SubBrickStats {
  Vec3u inner{0, 0, 0};
  std::uint32_t ghost = 0;
  std::vector<std::vector<BrickMinMax>> levels;  // [level][scanline index in the small grid]
};

// Per level and component: counts of the level's voxels (each voxel once,
// ghosts excluded) by the top 16 bits of their order-preserving key (see the
// spec), so bins are exact values for 8- and 16-bit types. NaNs count apart.
struct LevelHistogram {
  std::uint32_t first_bin = 0;
  std::vector<std::uint64_t> counts;  // bins first_bin .. first_bin + counts.size() - 1
  std::uint64_t nan_count = 0;
};

// The inclusive value range of histogram bin `bin` for this type.
BRICKFMT_API void histogram_bin_range(VoxelType type, std::uint32_t bin, ScalarBits* lo, ScalarBits* hi);
// Number of bins the type uses: 256 for 8-bit types, 65536 otherwise.
BRICKFMT_API std::uint32_t histogram_bin_count(VoxelType type);

}  // namespace brickfmt
