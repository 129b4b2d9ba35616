// make_brick_order: validates the grid, allocates once, dispatches to one curve writer.
#include "brickfmt/layout.hpp"
#include "curves_internal.hpp"

namespace brickfmt {

std::vector<std::uint64_t> make_brick_order(Layout layout, std::array<std::uint64_t, 3> grid, std::uint64_t seed) {
  std::uint64_t count = 1;
  for (std::uint64_t extent : grid) {
    if (extent == 0) return {};
    // No exceptions in this library: an unrepresentable grid gives the same empty answer
    // as an empty one; callers validate grids before asking (layout.hpp).
    if (__builtin_mul_overflow(count, extent, &count)) return {};
  }
  std::vector<std::uint64_t> order(count);
  const std::span<std::uint64_t> out(order);
  switch (layout) {
    case Layout::kScanline:
      layout_detail::write_scanline_order(out);
      return order;
    case Layout::kMorton:
      layout_detail::write_morton_order(grid, out);
      return order;
    case Layout::kHilbert:
      layout_detail::write_hilbert_order(grid, out);
      return order;
    case Layout::kRandom:
      layout_detail::write_random_order(seed, out);
      return order;
  }
  return {};  // an enumerator value no Layout names
}

}  // namespace brickfmt
