// Level and brick geometry: the anisotropy-aware level schedule and the boxes
// that bricks cover. Pure functions; the spec (spec/FORMAT.md §Levels) states
// the same rules, and files store their result explicitly.
//
//   auto levels = brickfmt::plan_levels(desc.dims, desc.spacing, desc.origin, {64, 64, 64});
//   for (const auto& lv : levels) std::cout << lv.dims[0] << "x" << lv.dims[1] << "x" << lv.dims[2];
#pragma once

#include <cstdint>
#include <vector>

#include "brickfmt/export.hpp"
#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"

namespace brickfmt {

// Sane limits a writer and a reader both enforce.
inline constexpr std::uint64_t kMaxAxisExtent = std::uint64_t{1} << 40;
inline constexpr std::uint64_t kMaxVoxels = std::uint64_t{1} << 52;
inline constexpr std::uint64_t kMaxBrickInner = 4096;
inline constexpr std::uint64_t kMaxBrickVoxels = std::uint64_t{1} << 27;  // stored box, with ghosts
inline constexpr std::uint32_t kMaxGhost = 4;
inline constexpr std::uint32_t kMaxLevels = 192;

struct LevelGeometry {
  Vec3u dims{0, 0, 0};
  Vec3u factors{1, 1, 1};  // level-0 voxels per voxel of this level, per axis (powers of two)
  Vec3d spacing{1, 1, 1};  // level-0 spacing × factors
  Vec3d origin{0, 0, 0};   // centre of voxel (0,0,0): origin0 + spacing0 × (factors − 1) / 2
  Vec3u brick_grid{0, 0, 0};
};

// A half-open box [lo, hi) of voxels in one level.
struct Box {
  Vec3u lo{0, 0, 0};
  Vec3u hi{0, 0, 0};
  Vec3u extent() const { return {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]}; }
  std::uint64_t voxels() const { return product(extent()); }
};

// Which axes level k+1 halves, given level k's dims and spacing: every axis of
// extent > 1 whose spacing is within a factor √2 of the finest such axis
// (relative tolerance 1e-9). Never empty while some extent is > 1.
BRICKFMT_API std::array<bool, 3> axes_to_halve(const Vec3u& dims, const Vec3d& spacing);

// The whole schedule: level 0 is the volume; each next level halves the axes
// above (an axis of n voxels becomes ceil(n / 2)); it stops at the first level
// that fits in one brick. Preconditions: validate_volume_geometry() passed.
BRICKFMT_API std::vector<LevelGeometry> plan_levels(const Vec3u& dims, const Vec3d& spacing, const Vec3d& origin,
                                                    const Vec3u& brick_inner);

// Checks dims, spacing and origin against the limits above. Errors: kInvalidArgument.
BRICKFMT_API Status validate_volume_geometry(const Vec3u& dims, const Vec3d& spacing, const Vec3d& origin);
// Checks brick inner size and ghost width. Errors: kInvalidArgument.
BRICKFMT_API Status validate_brick_shape(const Vec3u& brick_inner, std::uint32_t ghost);

BRICKFMT_API Vec3u brick_grid_for(const Vec3u& dims, const Vec3u& brick_inner);
// Inner (ghost-free) box of brick `pos`; edge bricks are smaller.
BRICKFMT_API Box brick_inner_box(const Vec3u& level_dims, const Vec3u& brick_inner, const Vec3u& pos);
// Stored box: the inner box grown by `ghost` on every side. It may reach outside
// the level; those voxels replicate the nearest edge voxel (clamp).
BRICKFMT_API Vec3u brick_stored_dims(const Vec3u& level_dims, const Vec3u& brick_inner, std::uint32_t ghost,
                                     const Vec3u& pos);

// Number of level-0 voxels along one axis under voxel `i` of a level with
// factor `f` over `n0` level-0 voxels (the last voxel takes what remains).
inline std::uint64_t footprint_extent(std::uint64_t i, std::uint64_t f, std::uint64_t n0) {
  const std::uint64_t begin = i * f;
  const std::uint64_t end = begin + f < n0 ? begin + f : n0;
  return end - begin;
}

}  // namespace brickfmt
