// Wide accumulators for the exact integer mean: every coarse voxel is the mean of its
// whole level-0 footprint, rounded once (spec/FORMAT.md §10.1). Float means: float_mean.hpp.
#pragma once

#include <cstdint>
#include <type_traits>

namespace brickfmt::detail {

__extension__ typedef __int128 Int128;  // GCC/Clang extension; __extension__ silences -Wpedantic

// 8/16-bit: int64 (footprints below 2^47 voxels cannot overflow it; resolve_build_plan
// rejects the impractical plans — more than 2^47 voxels under one coarse voxel — that could).
// 32/64-bit integers: __int128 (values < 2^64 × footprints ≤ 2^52 voxels).
template <class T>
struct WideOf {
  static_assert(std::is_integral_v<T>, "integers only; float means: float_mean.hpp");
  using type = std::conditional_t<(sizeof(T) <= 2), std::int64_t, Int128>;
};
template <class T>
using Wide = typename WideOf<T>::type;

// sum / count rounded to nearest, ties to even.
template <class T>
inline T round_mean(Wide<T> sum, std::uint64_t count) {
  using W = Wide<T>;
  const W n = static_cast<W>(count);
  W q = sum / n;  // truncates toward zero
  W r = sum % n;  // same sign as sum
  if (r < 0) {    // make it floor division: r in [0, n)
    q -= 1;
    r += n;
  }
  const W twice = r * 2;
  if (twice > n || (twice == n && (q & 1) != 0)) q += 1;
  return static_cast<T>(q);
}

// round_mean for count = 2^shift without a division (the interior of every
// level): identical results, since floor division by 2^s is an arithmetic shift.
template <class T>
inline T round_mean_pow2(Wide<T> sum, int shift) {
  using W = Wide<T>;
  if (shift == 0) return static_cast<T>(sum);
  const W q = sum >> shift;  // arithmetic: floor
  const W r = sum - (q << shift);
  const W half = W(1) << (shift - 1);
  return static_cast<T>((r > half || (r == half && (q & 1) != 0)) ? q + 1 : q);
}

}  // namespace brickfmt::detail
