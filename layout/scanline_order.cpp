// kScanline: the identity order (x fastest, then y, then z).
#include <numeric>

#include "curves_internal.hpp"

namespace brickfmt::layout_detail {

void write_scanline_order(std::span<std::uint64_t> out) { std::iota(out.begin(), out.end(), std::uint64_t{0}); }

}  // namespace brickfmt::layout_detail
