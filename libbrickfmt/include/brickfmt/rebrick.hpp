// The rebricker (dissertation §3.5.2): a file stored with large bricks,
// presented as if it had been converted with smaller ones — same levels, a
// smaller inner size (any size up to the stored one) and its own ghost width.
// Each small brick is generated on request from cached decoded stored bricks
// and equals, voxel for voxel, the brick of a file converted natively at the
// small size (ghosts clamp at volume borders in both).
//
//   brickfmt::BrickCache cache(reader, 256 << 20, brickfmt::CachePolicy::kFrameAware);
//   auto view = brickfmt::RebrickedView::create(cache, {32, 32, 32}, 1);
//   std::vector<std::byte> b(view->brick_bytes(0, {3, 1, 2}, true));
//   auto s = view->read_brick(0, {3, 1, 2}, b, true);
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "brickfmt/brick_cache.hpp"
#include "brickfmt/export.hpp"
#include "brickfmt/format.hpp"
#include "brickfmt/reader.hpp"
#include "brickfmt/slab_source.hpp"

namespace brickfmt {

// A small brick's statistics, known without decoding anything.
struct RebrickedRecord {
  std::array<ScalarBits, 4> min{};
  std::array<ScalarBits, 4> max{};
  // True: exactly the min/max a native conversion would record. False: a
  // conservative bound (min ≤ true min, max ≥ true max) from the stored bricks.
  bool exact = false;
};

class BRICKFMT_API RebrickedView {
 public:
  // Errors: kInvalidArgument (inner size 0 or larger than the stored one, ghost > 4).
  static Result<RebrickedView> create(BrickCache& cache, const Vec3u& inner, std::uint32_t ghost);

  const Vec3u& brick_inner() const { return inner_; }
  std::uint32_t ghost() const { return ghost_; }
  std::size_t level_count() const;
  // The level with the small brick grid.
  const LevelGeometry& level(std::size_t k) const {
    if (k >= levels_.size()) detail::fail_precondition("RebrickedView::level: level index outside the file");
    return levels_[k];
  }
  Vec3u brick_dims(std::size_t k, const Vec3u& pos, bool with_ghosts) const;
  std::size_t brick_bytes(std::size_t k, const Vec3u& pos, bool with_ghosts) const;

  // Generates small brick `pos` of level k into `out` (exactly brick_bytes()).
  // Errors: kInvalidArgument, and those of the cache (kIo, kCorrupt).
  Status read_brick(std::size_t k, const Vec3u& pos, std::span<std::byte> out, bool with_ghosts) const;
  // Statistics without decoding: exact when the file stores a sub-brick table
  // for this inner size and ghost, else the stored bricks' conservative bound.
  RebrickedRecord record(std::size_t k, const Vec3u& pos) const;
  // The exact min/max of a small brick, computed by generating it.
  Result<RebrickedRecord> exact_record(std::size_t k, const Vec3u& pos) const;

 private:
  RebrickedView(BrickCache& cache, const Vec3u& inner, std::uint32_t ghost);
  // Voxels of `box` (inside level k) gathered from the stored bricks.
  Status gather(std::size_t k, const Box& box, std::byte* out) const;
  BrickCache* cache_;
  const Reader* reader_;
  Vec3u inner_;
  std::uint32_t ghost_;
  std::vector<LevelGeometry> levels_;
  const SubBrickStats* stats_ = nullptr;
};

// Level L of a .brick file as a SlabSource (through a cache), so that a file can
// be converted again — with other bricks, ghosts, codec or layout — without the
// original input. Slabs come from one row of stored bricks at a time.
class BRICKFMT_API BrickFileSource final : public SlabSource {
 public:
  BrickFileSource(BrickCache& cache, std::size_t level = 0);
  const VolumeDesc& describe() const override { return desc_; }
  Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override;

 private:
  BrickCache& cache_;
  std::size_t level_;
  VolumeDesc desc_;
};

}  // namespace brickfmt
