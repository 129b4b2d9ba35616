#include "build/build_plan.hpp"

#include <unistd.h>

#define ZSTD_STATIC_LINKING_ONLY  // ZSTD_estimateCCtxSize_usingCParams: sizing the budget
#include <zstd.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "build/float_mean.hpp"
#include "build/wide_sum.hpp"
#include "codec/codec.hpp"
#include "format/scalar_traits.hpp"

namespace brickfmt {

std::uint64_t default_memory_budget() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGESIZE);
  const std::uint64_t physical = pages > 0 && page > 0 ? std::uint64_t(pages) * std::uint64_t(page) : (8ull << 30);
  return std::min<std::uint64_t>(2ull << 30, physical / 4);
}

namespace detail {
namespace {

// Bytes per voxel and component of a pending plane of mean sums (cascade.cpp): the sum, and
// for floats the worst case of the exact pool, one entry per sum (float_mean.hpp) — reached
// only by data whose every footprint sum needs the exact accumulator, but then reached.
std::size_t mean_sum_bytes(VoxelType t) {
  return dispatch_voxel_type(t, [](auto v) -> std::size_t {
    using T = decltype(v);
    if constexpr (std::is_floating_point_v<T>)
      return sizeof(FloatSlot<T>) + sizeof(ExactSum<T>);
    else
      return sizeof(Wide<T>);
  });
}

// Allowance for what is not counted buffer by buffer: the output write buffer,
// the stager's chunk granularity, TBB, the allocator, code and the index.
constexpr std::uint64_t kSlack = 24ull << 20;

}  // namespace

std::uint64_t ring_capacity(const Vec3u& level_dims, const Vec3u& brick_inner, std::uint32_t ghost) {
  return std::min<std::uint64_t>(std::max<std::uint64_t>(brick_inner[2] + 2 * ghost, 2), level_dims[2]);
}

Result<BuildPlan> resolve_build_plan(const VolumeDesc& volume, const BuildOptions& o) {
  BRICKFMT_RETURN_IF_ERROR(validate_volume_geometry(volume.dims, volume.spacing, volume.origin));
  BRICKFMT_RETURN_IF_ERROR(validate_brick_shape(o.brick_inner, o.ghost));
  if (volume.components < 1 || volume.components > 4) {
    return invalid_argument("components must be 1..4, got " + std::to_string(volume.components));
  }
  BuildPlan plan;
  FileDescription& d = plan.desc;
  d.volume = volume;
  for (const auto& [k, v] : o.extra_metadata) set_metadata(d.volume.metadata, k, v);
  d.brick_inner = o.brick_inner;
  d.ghost = o.ghost;
  d.layout = o.layout;
  d.layout_seed = o.layout_seed;
  d.filter = o.filter;
  d.codec = o.codec;
  if (d.codec.level == 0) d.codec.level = default_codec_level(d.codec.id);
  d.levels = plan_levels(volume.dims, volume.spacing, volume.origin, o.brick_inner);
  for (const LevelGeometry& lv : d.levels) {
    for (int a = 0; a < 3; ++a) {
      if (!std::isfinite(lv.spacing[a]) || !std::isfinite(lv.origin[a])) {
        return invalid_argument("spacing " + std::to_string(volume.spacing[a]) + " times the downsampling factor " +
                                std::to_string(lv.factors[a]) + " is not a finite number");
      }
    }
  }
  if (voxel_type_size(volume.type) <= 2) {
    const Vec3u& f = d.levels.back().factors;
    if (static_cast<long double>(f[0]) * static_cast<long double>(f[1]) * static_cast<long double>(f[2]) >
        static_cast<long double>(std::uint64_t{1} << 47)) {
      return invalid_argument("more than 2^47 voxels would fall under one coarse voxel; use a larger brick");
    }
  }
  // Keys unique (last value wins) and within the limits readers enforce (spec: Metadata).
  Metadata unique;
  for (auto& [k, v] : d.volume.metadata) set_metadata(unique, k, v);
  d.volume.metadata = std::move(unique);
  if (d.volume.metadata.size() > 1000000) return invalid_argument("more than a million metadata entries");
  for (const auto& [k, v] : d.volume.metadata) {
    if (k.size() > 64 * 1024 || v.size() > 16 * 1024 * 1024) {
      return invalid_argument("metadata key '" + k.substr(0, 64) + "' or its value is longer than 64 KiB / 16 MiB");
    }
  }

  plan.encode.type = volume.type;
  plan.encode.components = volume.components;
  plan.encode.ghost = o.ghost;
  plan.encode.brick_inner = o.brick_inner;
  plan.encode.codec = d.codec;
  plan.encode.shuffle = o.shuffle;
  // Lossy options (format 1.2): float data only, one lossy transform, and no
  // sub-brick tables (they would describe the lossless values, not the decoded ones).
  const bool zfp = d.codec.id == CodecId::kZfp;
  if (o.quantize_bits != 0 && o.quantize_bits != 8 && o.quantize_bits != 16) {
    return invalid_argument("quantize: the code width must be 8 or 16 bits, got " + std::to_string(o.quantize_bits));
  }
  if (zfp || o.quantize_bits != 0) {
    const std::string what = zfp ? "the zfp codec" : "quantize " + std::to_string(o.quantize_bits);
    if (!voxel_type_is_float(volume.type)) {
      return invalid_argument(what + " is lossy and for float32/float64 data only; this volume is " +
                              voxel_type_name(volume.type) + ": use a lossless codec (lz4, zstd, ...) instead");
    }
    if (zfp && o.quantize_bits != 0) {
      return invalid_argument(
          "quantize and zfp do not combine: quantisation is followed by a lossless codec (e.g. zstd)");
    }
    if (!o.sub_brick_stats.empty()) {
      return invalid_argument(what +
                              ": sub-brick statistics are not available for lossy files (they would describe "
                              "the lossless values); rebricked views compute min/max from the decoded bricks instead");
    }
    BRICKFMT_RETURN_IF_ERROR(resolve_codec_level(d.codec).status());
  }
  if (zfp) {
    plan.encode.zfp_accuracy = d.codec.accuracy;
    plan.encode.codec = CodecSpec{CodecId::kLz4, default_codec_level(CodecId::kLz4)};  // bricks zfp cannot hold
  }
  plan.encode.quantize_bits = o.quantize_bits;

  for (const SubBrickShape& s : o.sub_brick_stats) {
    BRICKFMT_RETURN_IF_ERROR(validate_brick_shape(s.inner, s.ghost));
    for (int a = 0; a < 3; ++a) {
      if (s.inner[a] > o.brick_inner[a]) {
        return invalid_argument("sub-brick size " + std::to_string(s.inner[a]) + " is larger than the brick size " +
                                std::to_string(o.brick_inner[a]));
      }
    }
    if (std::find(plan.sub_bricks.begin(), plan.sub_bricks.end(), s) == plan.sub_bricks.end())
      plan.sub_bricks.push_back(s);
  }
  for (const LevelGeometry& lv : d.levels) {
    plan.level_first_record.push_back(plan.record_count);
    plan.record_count += product(lv.brick_grid);
  }
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  plan.threads = o.threads == 0 ? hw : o.threads;
  plan.memory_budget = o.memory_budget == 0 ? default_memory_budget() : o.memory_budget;
  plan.working_bytes = estimate_build_memory(volume, o);
  return plan;
}

}  // namespace detail

std::uint64_t estimate_build_memory(const VolumeDesc& volume, const BuildOptions& o) {
  using namespace detail;
  if (!validate_volume_geometry(volume.dims, volume.spacing, volume.origin) ||
      !validate_brick_shape(o.brick_inner, o.ghost) || volume.components < 1 || volume.components > 4) {
    return 0;  // build_file reports what is wrong
  }
  const std::uint64_t vb = volume.voxel_bytes();
  const std::uint64_t bins = histogram_bin_count(volume.type);
  const auto levels = plan_levels(volume.dims, volume.spacing, volume.origin, o.brick_inner);
  const unsigned threads = o.threads == 0 ? std::max(1u, std::thread::hardware_concurrency()) : o.threads;
  std::uint64_t bytes = 0, records = 0;
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const LevelGeometry& lv = levels[k];
    bytes += ring_capacity(lv.dims, o.brick_inner, o.ghost) * lv.dims[0] * lv.dims[1] * vb;
    for (const SubBrickShape& s : o.sub_brick_stats) {
      // The table, row partials (ny × columns) and a few rows of accumulators.
      const Vec3u g = brick_grid_for(lv.dims, s.inner);
      bytes += product(g) * (sizeof(BrickMinMax) + 16 * volume.components);
      bytes += (lv.dims[1] * g[0] + 16 * g[0] * g[1]) * volume.components * 2 * voxel_type_size(volume.type);
    }
    if (k + 1 < levels.size() && o.filter == DownsampleFilter::kMean) {
      const std::uint64_t mx = levels[k + 1].dims[0], my = levels[k + 1].dims[1];
      bytes += mx * my * volume.components * mean_sum_bytes(volume.type);
      if (voxel_type_is_float(volume.type)) {
        bytes += my * 32 + threads * mx * volume.components * 8;  // row pools; a row of flags per task
      }
    }
    bytes += bins * volume.components * 8;  // the level's histogram
    records += product(lv.brick_grid);
  }
  const std::uint64_t brick =
      (o.brick_inner[0] + 2 * o.ghost) * (o.brick_inner[1] + 2 * o.ghost) * (o.brick_inner[2] + 2 * o.ghost) * vb;
  // Per thread: raw + shuffled + compressed (≈ raw) + sample; a 64-bit histogram and two
  // 32-bit ones; the codec's own state.
  std::uint64_t codec_state = 0;
  const int level = o.codec.level == 0 ? default_codec_level(o.codec.id) : o.codec.level;
  if (o.codec.id == CodecId::kZstd) {
    codec_state = ZSTD_estimateCCtxSize_usingCParams(ZSTD_getCParams(level, brick, 0));
  } else if (o.codec.id == CodecId::kBzip2) {
    codec_state = 400000ull * static_cast<std::uint64_t>(std::max(level, 1)) +
                  (1ull << 20);  // bzip2: ~400 kB per 100k block + tables
  } else if (o.codec.id == CodecId::kLz4hc) {
    codec_state = 256 << 10;
  }
  // Lossy coding: the decoded brick, the quantised codes and zfp's output and word buffer.
  const bool lossy = o.codec.id == CodecId::kZfp || o.quantize_bits != 0;
  const std::uint64_t lossy_buffers = lossy ? 4 * brick : 0;
  bytes += threads * (3 * brick + brick / 64 + 40000 + bins * volume.components * 16 + codec_state + lossy_buffers);
  // Records, stager slots, the disk order and the encoded index (built at assembly).
  bytes += records * (sizeof(BrickRecord) + 24 + 16 + 32 + 16 * volume.components);
  return bytes + kSlack;
}

}  // namespace brickfmt
