// kMorton: Z-order. The result equals sorting all in-grid bricks by their Morton code
// (bits interleaved x, y, z from the lowest bit up; an axis shorter than the others just
// contributes zero bits), but is produced in O(bricks) without a sort: a depth-first walk
// of the implicit octree over the next power-of-two cube, visiting children in code order
// and skipping every child whose corner lies outside the grid. Each visited node holds at
// least one brick and node counts shrink geometrically per level, so the walk is O(bricks)
// even for 1x1xN or 4096x4096x2.
#include <algorithm>
#include <cassert>

#include "curves_internal.hpp"

namespace brickfmt::layout_detail {
namespace {

// Nodes of at most 8x8x8 that lie wholly inside the grid are copied from a table instead of
// walked: that removes almost all recursion. The first 8^l entries of the table are the
// Morton order of the 2^l cube at the corner, so one table serves levels 0..3.
constexpr int kTableLevel = 3;
constexpr std::uint64_t kTableSize = std::uint64_t{1} << (3 * kTableLevel);

class MortonWriter {
 public:
  MortonWriter(const Grid& grid, std::uint64_t* out)
      : grid_(grid), stride_y_(grid[0]), stride_z_(grid[0] * grid[1]), out_(out) {
    for (std::uint64_t code = 0; code < kTableSize; ++code) {
      std::array<std::uint64_t, 3> d{};
      for (int bit = 0; bit < kTableLevel; ++bit) {
        for (int axis = 0; axis < 3; ++axis) d[axis] |= ((code >> (3 * bit + axis)) & 1) << bit;
      }
      table_[code] = d[0] + stride_y_ * d[1] + stride_z_ * d[2];
    }
  }

  // Emits, in Morton order, the in-grid bricks of the 2^level cube with corner (x, y, z);
  // the corner itself is in the grid. Returns the next unwritten slot.
  std::uint64_t* walk(std::uint64_t x, std::uint64_t y, std::uint64_t z, int level) {
    const std::uint64_t size = std::uint64_t{1} << level;
    // Where the grid is one brick thick in two axes (1x1xN, or the tail of a thin grid), only
    // the third axis contributes code bits inside this node: the order is a straight run.
    const std::uint64_t ex = std::min(size, grid_[0] - x);
    const std::uint64_t ey = std::min(size, grid_[1] - y);
    const std::uint64_t ez = std::min(size, grid_[2] - z);
    if ((ex == 1) + (ey == 1) + (ez == 1) >= 2) {
      const std::uint64_t base = x + stride_y_ * y + stride_z_ * z;
      const std::uint64_t count = ex * ey * ez;
      const std::uint64_t step = ex > 1 ? 1 : (ey > 1 ? stride_y_ : stride_z_);
      for (std::uint64_t i = 0; i < count; ++i) *out_++ = base + i * step;
      return out_;
    }
    if (level <= kTableLevel && ex == size && ey == size && ez == size) {
      const std::uint64_t base = x + stride_y_ * y + stride_z_ * z;
      const std::uint64_t count = std::uint64_t{1} << (3 * level);
      for (std::uint64_t i = 0; i < count; ++i) *out_++ = base + table_[i];
      return out_;
    }
    assert(level > 0);  // a 1x1x1 node was emitted as a run above
    const std::uint64_t half = size >> 1;
    for (int child = 0; child < 8; ++child) {  // child bits: x lowest, as in the code
      const std::uint64_t cx = x + ((child & 1) ? half : 0);
      const std::uint64_t cy = y + ((child & 2) ? half : 0);
      const std::uint64_t cz = z + ((child & 4) ? half : 0);
      if (cx < grid_[0] && cy < grid_[1] && cz < grid_[2]) walk(cx, cy, cz, level - 1);
    }
    return out_;
  }

 private:
  Grid grid_;
  std::uint64_t stride_y_;
  std::uint64_t stride_z_;
  std::uint64_t* out_;
  std::array<std::uint64_t, kTableSize> table_{};
};

}  // namespace

void write_morton_order(const Grid& grid, std::span<std::uint64_t> out) {
  const std::uint64_t longest = std::max({grid[0], grid[1], grid[2]});
  int levels = 0;  // the smallest cube 2^levels that covers the grid
  while (levels < 63 && (std::uint64_t{1} << levels) < longest) ++levels;
  MortonWriter writer(grid, out.data());
  [[maybe_unused]] const std::uint64_t* end = writer.walk(0, 0, 0, levels);
  assert(end == out.data() + out.size());
}

}  // namespace brickfmt::layout_detail
