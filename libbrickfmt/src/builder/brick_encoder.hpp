// Cutting one brick out of a level's plane window (with its clamped ghost
// shell), its statistics, and its record: the payload the codec chain makes of it
// (codec/payload_encoder.hpp), or none for a constant brick; the checksum.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "brickfmt/builder.hpp"
#include "brickfmt/format.hpp"
#include "builder/plane_ring.hpp"
#include "codec/payload_encoder.hpp"

namespace brickfmt::detail {

// The chain as the encoder runs it, and where bricks are cut.
struct EncodeSettings : ChainSettings {
  std::uint32_t ghost = 0;
  Vec3u brick_inner{1, 1, 1};
};

// Per-thread buffers, reused from brick to brick.
struct EncodeScratch : PayloadScratch {
  std::vector<std::byte> raw;  // the brick's stored box, as cut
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
