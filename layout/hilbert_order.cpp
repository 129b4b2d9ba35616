// kHilbert: the generalized Hilbert curve ("gilbert3d", Jakub Cerveny, 2018), which fills a
// cuboid of any size, not only 2^k cubes. Written from the published algorithm; the order
// is the one the reference gilbert3d(width=gx, height=gy, depth=gz) yields, so spec readers
// can use that implementation to cross-check.
//
// A block is a corner p and three edge vectors a (major axis), b, c, each along one axis,
// possibly negative. The block is split so the curve enters at p and leaves at the far end
// of a: in two along a when it is much longer than b and c, in three when one of b, c is
// short, otherwise in five (the 3D Hilbert template). Halves are rounded to even lengths
// where possible, because an odd/even split forces a non-face step; with all extents even
// every step is a face step; odd extents leave a few short jumps (measured: 0.1-2% of steps,
// Manhattan distance <= 4; see layout_test.cpp). Rows and 2x2x2 cells are emitted directly.
// Every call emits bricks or splits a non-empty block (empty remainders return at once), so
// the work is O(bricks); the recursion depth is O(log(longest extent)).
#include <cassert>
#include <cstdlib>

#include "curves_internal.hpp"

namespace brickfmt::layout_detail {
namespace {

struct Vec {
  std::int64_t x, y, z;
};
Vec operator+(Vec l, Vec r) { return {l.x + r.x, l.y + r.y, l.z + r.z}; }
Vec operator-(Vec l, Vec r) { return {l.x - r.x, l.y - r.y, l.z - r.z}; }
Vec operator-(Vec v) { return {-v.x, -v.y, -v.z}; }

// Edge vectors have one non-zero component, so the sum is the signed length.
std::int64_t length(Vec v) { return std::abs(v.x + v.y + v.z); }
std::int64_t sign(std::int64_t v) { return (v > 0) - (v < 0); }
Vec unit(Vec v) { return {sign(v.x), sign(v.y), sign(v.z)}; }
// Floor division (C++20 defines >> on negatives as arithmetic), as in the reference:
// truncation would round negative edges the other way and give a different curve.
Vec floor_half(Vec v) { return {v.x >> 1, v.y >> 1, v.z >> 1}; }

class HilbertWriter {
 public:
  HilbertWriter(const Grid& grid, std::span<std::uint64_t> out)
      : stride_y_(grid[0]), stride_z_(grid[0] * grid[1]), out_(out.data()), end_(out.data() + out.size()) {}

  void generate(Vec p, Vec a, Vec b, Vec c) {
    const std::int64_t w = length(a);
    const std::int64_t h = length(b);
    const std::int64_t d = length(c);
    if (w == 0 || h == 0 || d == 0) return;  // an empty remainder of an uneven split
    const Vec da = unit(a);
    const Vec db = unit(b);
    const Vec dc = unit(c);
    if (h == 1 && d == 1) return emit_row(p, da, w);
    if (w == 1 && d == 1) return emit_row(p, db, h);
    if (w == 1 && h == 1) return emit_row(p, dc, d);
    if (w == 2 && h == 2 && d == 2) return emit_cell(p, da, db, dc);

    Vec a2 = floor_half(a);
    Vec b2 = floor_half(b);
    Vec c2 = floor_half(c);
    if (length(a2) % 2 != 0 && w > 2) a2 = a2 + da;  // prefer even halves
    if (length(b2) % 2 != 0 && h > 2) b2 = b2 + db;
    if (length(c2) % 2 != 0 && d > 2) c2 = c2 + dc;

    if (2 * w > 3 * h && 2 * w > 3 * d) {  // long along a: split a only
      generate(p, a2, b, c);
      generate(p + a2, a - a2, b, c);
    } else if (3 * h > 4 * d) {  // c is short: do not split it
      generate(p, b2, c, a2);
      generate(p + b2, a, b - b2, c);
      generate(p + (a - da) + (b2 - db), -b2, c, -(a - a2));
    } else if (3 * d > 4 * h) {  // b is short: do not split it
      generate(p, c2, a2, b);
      generate(p + c2, a, b, c - c2);
      generate(p + (a - da) + (c2 - dc), -c2, -(a - a2), b);
    } else {  // split all three
      generate(p, b2, c2, a2);
      generate(p + b2, c, a2, b - b2);
      generate(p + (b2 - db) + (c - dc), a, -b2, -(c - c2));
      generate(p + (a - da) + b2 + (c - dc), -c, -(a - a2), b - b2);
      generate(p + (a - da) + (b2 - db), -b2, c2, -(a - a2));
    }
  }

  bool full() const { return out_ == end_; }

 private:
  // The 2x2x2 cell in the order the split-all-three case reaches through five calls, written
  // out: most bricks of an even grid end in such a cell, so this triples the speed.
  void emit_cell(Vec p, Vec da, Vec db, Vec dc) {
    assert(end_ - out_ >= 8);
    const Vec cell[8] = {p, p + db, p + db + dc, p + dc, p + dc + da, p + da + db + dc, p + da + db, p + da};
    for (const Vec& v : cell) *out_++ = to_index(v);
  }
  void emit_row(Vec p, Vec step, std::int64_t count) {
    assert(count <= end_ - out_);
    // Unsigned wrap-around makes a negative step work in the index domain.
    std::uint64_t index = to_index(p);
    const std::uint64_t delta = to_index(step);
    for (std::int64_t i = 0; i < count; ++i, index += delta) *out_++ = index;
  }
  std::uint64_t to_index(Vec v) const {
    return static_cast<std::uint64_t>(v.x) + stride_y_ * static_cast<std::uint64_t>(v.y) +
           stride_z_ * static_cast<std::uint64_t>(v.z);
  }

  std::uint64_t stride_y_;
  std::uint64_t stride_z_;
  std::uint64_t* out_;
  std::uint64_t* end_;
};

}  // namespace

void write_hilbert_order(const Grid& grid, std::span<std::uint64_t> out) {
  // Extents fit in int64: the grid fits in memory (layout.hpp precondition).
  const Vec x{static_cast<std::int64_t>(grid[0]), 0, 0};
  const Vec y{0, static_cast<std::int64_t>(grid[1]), 0};
  const Vec z{0, 0, static_cast<std::int64_t>(grid[2])};
  HilbertWriter writer(grid, out);
  if (grid[0] >= grid[1] && grid[0] >= grid[2]) {  // the longest axis is the major one
    writer.generate({0, 0, 0}, x, y, z);
  } else if (grid[1] >= grid[0] && grid[1] >= grid[2]) {
    writer.generate({0, 0, 0}, y, x, z);
  } else {
    writer.generate({0, 0, 0}, z, x, y);
  }
  assert(writer.full());
}

}  // namespace brickfmt::layout_detail
