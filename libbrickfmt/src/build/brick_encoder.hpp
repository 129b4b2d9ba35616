// Cutting one brick out of a level's plane window (with its clamped ghost
// shell), its statistics, and its encoding: shuffle, compress, checksum.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "brickfmt/builder.hpp"
#include "brickfmt/format.hpp"
#include "build/plane_ring.hpp"

namespace brickfmt::detail {

struct EncodeSettings {
  VoxelType type = VoxelType::kU8;
  std::uint32_t components = 1;
  std::uint32_t ghost = 0;
  Vec3u brick_inner{1, 1, 1};
  CodecSpec codec;  // a lossless codec: the requested one, or (zfp) the one for bricks zfp cannot hold
  ShuffleMode shuffle = ShuffleMode::kAuto;
  double zfp_accuracy = 0;     // > 0: zfp in fixed-accuracy mode first (format 1.2)
  unsigned quantize_bits = 0;  // 8 or 16: quantise, then `codec` (format 1.2)
  bool lossy() const { return zfp_accuracy > 0 || quantize_bits != 0; }
};

// What lossy coding did to one brick: 0 and 0 for a brick stored exactly.
struct BrickLoss {
  double max_abs_error = 0;  // measured over the whole stored box
  double nominal = 0;        // zfp: the tolerance; quantise: the largest scale/2
  bool lossy = false;
};

// Per-thread buffers, reused from brick to brick.
struct EncodeScratch {
  std::vector<std::byte> raw, shuffled, compressed, sample;
  std::vector<std::byte> decoded, quantized, zfp;  // lossy coding: the decoded brick and the transforms' output
  // Histogram counts of the inner voxels, [component][bin], since the last merge.
  std::vector<std::uint64_t> histogram;
  std::vector<std::uint64_t> nan_counts;
  // Two interleaved 32-bit tables per component for the brick being encoded.
  std::vector<std::uint32_t> hist32;
  // Per component, the bin range [lo, hi] touched since the last merge (lo > hi: none).
  std::vector<std::pair<std::uint32_t, std::uint32_t>> touched;
};

// Fills record (all but offset) and returns the bytes to store (a view into
// scratch; empty for constant bricks). Adds the inner voxels to scratch.histogram.
// With lossy settings, statistics (min/max, histogram) describe the decoded voxels,
// and `loss` says what the brick's coding lost. Bricks that are constant, hold a
// non-finite value, miss zfp's tolerance or do not shrink are stored exactly.
Result<std::span<const std::byte>> encode_brick(const EncodeSettings& s, const PlaneRing& ring, const Vec3u& level_dims,
                                                const Vec3u& pos, EncodeScratch& scratch, BrickRecord* record,
                                                BrickLoss* loss);

// Copies the stored box of brick `pos` (inner box ± ghost, clamped) into `out`.
void gather_brick(const EncodeSettings& s, const PlaneRing& ring, const Vec3u& level_dims, const Vec3u& pos,
                  std::byte* out);

}  // namespace brickfmt::detail
