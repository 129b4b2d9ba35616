#include "builder/build_plan.hpp"

#define ZSTD_STATIC_LINKING_ONLY  // ZSTD_estimateCCtxSize_usingCParams: sizing the budget
#include <zstd.h>

#include <algorithm>

#include "builder/wide_sum.hpp"
#include "codec/codec.hpp"
#include "format/scalar_traits.hpp"

namespace brickfmt {
namespace detail {
namespace {

std::size_t wide_size(VoxelType t) {
  return dispatch_voxel_type(t, [](auto v) { return sizeof(Wide<decltype(v)>); });
}

// Allowance for what is not counted buffer by buffer: the output write buffer,
// the stager's chunk granularity, TBB, the allocator, code and the index.
constexpr std::uint64_t kSlack = 24ull << 20;

}  // namespace

std::uint64_t ring_capacity(const Vec3u& level_dims, const Vec3u& brick_inner, std::uint32_t ghost) {
  return std::min<std::uint64_t>(std::max<std::uint64_t>(brick_inner[2] + 2 * ghost, 2), level_dims[2]);
}

Result<BuildPlan> resolve_build_plan(const VolumeDesc& volume, const BuildOptions& options) {
  BRICKFMT_ASSIGN_OR_RETURN(const BuildOptions o, resolve_build_options(volume, options));
  BuildPlan plan;
  FileDescription& d = plan.desc;
  d.volume = volume;
  for (const auto& [k, v] : o.extra_metadata) set_metadata(d.volume.metadata, k, v);
  // Keys unique (last value wins), as readers require (spec: Metadata).
  Metadata unique;
  for (auto& [k, v] : d.volume.metadata) set_metadata(unique, k, v);
  d.volume.metadata = std::move(unique);
  d.brick_inner = o.brick_inner;
  d.ghost = o.ghost;
  d.layout = o.layout;
  d.layout_seed = o.layout_seed;
  d.downsample = o.downsample;
  d.codec = o.chain.codec;
  d.levels = plan_levels(volume.dims, volume.spacing, volume.origin, o.brick_inner);

  static_cast<ChainSettings&>(plan.encode) = chain_settings(o.chain, volume.type, volume.components);
  plan.encode.ghost = o.ghost;
  plan.encode.brick_inner = o.brick_inner;
  plan.sub_bricks = *o.sub_brick_stats;
  for (const LevelGeometry& lv : d.levels) {
    plan.level_first_record.push_back(plan.record_count);
    plan.record_count += product(lv.brick_grid);
  }
  plan.threads = o.threads;
  plan.memory_budget = o.memory_budget;
  plan.working_bytes = estimate_resolved_memory(volume, o);
  return plan;
}

std::uint64_t estimate_resolved_memory(const VolumeDesc& volume, const BuildOptions& o) {
  const std::uint64_t vb = volume.voxel_bytes();
  const std::uint64_t bins = histogram_bin_count(volume.type);
  const auto levels = plan_levels(volume.dims, volume.spacing, volume.origin, o.brick_inner);
  std::uint64_t bytes = 0, records = 0;
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const LevelGeometry& lv = levels[k];
    bytes += ring_capacity(lv.dims, o.brick_inner, o.ghost) * lv.dims[0] * lv.dims[1] * vb;
    for (const SubBrickShape& s : *o.sub_brick_stats) {
      // The table, row partials (ny × columns) and a few rows of accumulators.
      const Vec3u g = brick_grid_for(lv.dims, s.inner);
      bytes += product(g) * (sizeof(BrickMinMax) + 16 * volume.components);
      bytes += (lv.dims[1] * g[0] + 16 * g[0] * g[1]) * volume.components * 2 * voxel_type_size(volume.type);
    }
    if (k + 1 < levels.size() && o.downsample == DownsampleFilter::kMean) {
      bytes += levels[k + 1].dims[0] * levels[k + 1].dims[1] * volume.components * wide_size(volume.type);
    }
    bytes += bins * volume.components * 8;  // the level's histogram
    records += product(lv.brick_grid);
  }
  const unsigned threads = o.threads;
  const std::uint64_t brick =
      (o.brick_inner[0] + 2 * o.ghost) * (o.brick_inner[1] + 2 * o.ghost) * (o.brick_inner[2] + 2 * o.ghost) * vb;
  // Per thread: raw + shuffled + compressed (≈ raw) + sample; a 64-bit histogram and two
  // 32-bit ones; the codec's own state.
  std::uint64_t codec_state = 0;
  const CodecSpec& codec = o.chain.codec;
  const int level = codec.level;
  if (codec.id == CodecId::kZstd) {
    codec_state = ZSTD_estimateCCtxSize_usingCParams(ZSTD_getCParams(level, brick, 0));
  } else if (codec.id == CodecId::kBzip2) {
    codec_state = 400000ull * static_cast<std::uint64_t>(std::max(level, 1)) +
                  (1ull << 20);  // bzip2: ~400 kB per 100k block + tables
  } else if (codec.id == CodecId::kLz4hc) {
    codec_state = 256 << 10;
  }
  // Lossy coding: the decoded brick, the quantised codes and zfp's output and word buffer.
  const std::uint64_t lossy_buffers = o.chain.lossy() ? 4 * brick : 0;
  bytes += threads * (3 * brick + brick / 64 + 40000 + bins * volume.components * 16 + codec_state + lossy_buffers);
  // Records, stager slots, the disk order and the encoded index (built at assembly).
  bytes += records * (sizeof(BrickRecord) + 24 + 16 + 32 + 16 * volume.components);
  return bytes + kSlack;
}

}  // namespace detail

std::uint64_t estimate_build_memory(const VolumeDesc& volume, const BuildOptions& options) {
  const Result<BuildOptions> o = resolve_build_options(volume, options);
  return o ? detail::estimate_resolved_memory(volume, *o) : 0;  // 0: build_file reports what is wrong
}

}  // namespace brickfmt
