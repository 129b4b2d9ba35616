// kRandom: a reproducible shuffle, mainly to measure how much the other curves' locality
// is worth. spec/FORMAT.md copies this algorithm; any reader must reproduce it bit-exactly:
//
//   order = [0, 1, ..., n-1]                        (the scanline order)
//   state = seed                                    (splitmix64, all arithmetic mod 2^64)
//   next():  state += 0x9E3779B97F4A7C15
//            z = state
//            z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9
//            z = (z ^ (z >> 27)) * 0x94D049BB133111EB
//            return z ^ (z >> 31)
//   for i = n-1 down to 1:                          (Fisher-Yates)
//       j = next() % (i + 1)
//       swap(order[i], order[j])
//
// `% (i + 1)` has a modulo bias of at most (i+1)/2^64; we accept it because the point is
// an order that every platform reproduces from the seed, not a perfectly uniform one.
#include <utility>

#include "curves_internal.hpp"

namespace brickfmt::layout_detail {

void write_random_order(std::uint64_t seed, std::span<std::uint64_t> out) {
  write_scanline_order(out);
  SplitMix64 rng{seed};
  for (std::size_t i = out.size(); i-- > 1;) {
    const std::size_t j = static_cast<std::size_t>(rng.next() % (i + 1));
    std::swap(out[i], out[j]);
  }
}

}  // namespace brickfmt::layout_detail
