// Wide accumulators for the exact mean: every coarse voxel is the mean of its
// whole level-0 footprint, rounded once (spec/FORMAT.md §Downsampling).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace brickfmt::detail {

// The float64 mean relies on x87 extended precision (64-bit significand, 15-bit
// exponent): on a platform without it the file bytes would differ.
static_assert(std::numeric_limits<long double>::digits == 64,
              "brickfmt's exact float64 mean needs an 80-bit x87 long double");

__extension__ typedef __int128 Int128;  // GCC/Clang extension; __extension__ silences -Wpedantic

// 8/16-bit: int64 (footprints below 2^47 voxels cannot overflow it; resolve_build_plan
// rejects the impractical plans — more than 2^47 voxels under one coarse voxel — that could).
// 32/64-bit integers: __int128 (values < 2^64 × footprints ≤ 2^52 voxels).
// float32: double. float64: long double (x87 80-bit: 15-bit exponent, so no
// overflow or underflow for any finite double input).
template <class T>
struct WideOf {
  using type = Int128;
};
template <>
struct WideOf<std::uint8_t> {
  using type = std::int64_t;
};
template <>
struct WideOf<std::int8_t> {
  using type = std::int64_t;
};
template <>
struct WideOf<std::uint16_t> {
  using type = std::int64_t;
};
template <>
struct WideOf<std::int16_t> {
  using type = std::int64_t;
};
template <>
struct WideOf<float> {
  using type = double;
};
template <>
struct WideOf<double> {
  using type = long double;
};
template <class T>
using Wide = typename WideOf<T>::type;

// sum / count rounded to nearest, ties to even (integers); IEEE division and
// one rounding to T (floats).
template <class T>
inline T round_mean(Wide<T> sum, std::uint64_t count) {
  if constexpr (std::is_floating_point_v<T>) {
    return static_cast<T>(sum / static_cast<Wide<T>>(count));
  } else {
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
}

// round_mean for count = 2^shift without a division (the interior of every
// level): identical results, since floor division by 2^s is an arithmetic shift.
template <class T>
inline T round_mean_pow2(Wide<T> sum, int shift) {
  if constexpr (std::is_floating_point_v<T>) {
    return static_cast<T>(sum / static_cast<Wide<T>>(std::uint64_t{1} << shift));
  } else {
    using W = Wide<T>;
    if (shift == 0) return static_cast<T>(sum);
    const W q = sum >> shift;  // arithmetic: floor
    const W r = sum - (q << shift);
    const W half = W(1) << (shift - 1);
    return static_cast<T>((r > half || (r == half && (q & 1) != 0)) ? q + 1 : q);
  }
}

}  // namespace brickfmt::detail
