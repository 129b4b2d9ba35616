// The exact accumulator behind the float means (spec/FORMAT.md §10.1): a two's-complement
// fixed-point integer in units of the type's smallest subnormal, wide enough for the sum of
// any footprint of finite values, and the one correctly rounded division of such a sum by
// the footprint's voxel count. Used only where the fast sums (float_mean.hpp) cannot prove
// that they are exact; a few hundred instructions per use.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <optional>

namespace brickfmt::detail {

__extension__ typedef unsigned __int128 U128;  // GCC/Clang extension; __extension__ silences -Wpedantic

template <class T>
struct ExactSumShape;
template <>
struct ExactSumShape<float> {
  static constexpr int kLsb = -149;  // every float, and so every sum of floats, is a multiple of 2^-149
  static constexpr int kLimbs = 6;   // |sum| < 2^128 · 2^52 (2^52: the largest footprint): 329 bits + sign
  static constexpr int kDigits = 24;
};
template <>
struct ExactSumShape<double> {
  static constexpr int kLsb = -1074;
  static constexpr int kLimbs = 34;  // |sum| < 2^1024 · 2^52: 2150 bits + sign
  static constexpr int kDigits = 53;
};

template <class T>
class ExactSum {
  using Shape = ExactSumShape<T>;
  static constexpr int kLimbs = Shape::kLimbs;
  using Limbs = std::array<std::uint64_t, kLimbs>;

 public:
  // Adds a finite double that is a multiple of 2^kLsb: a T value, or an exact sum of T values.
  void add(double x) {
    const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
    const int biased = static_cast<int>((bits >> 52) & 0x7FF);
    std::uint64_t m = bits & ((std::uint64_t{1} << 52) - 1);
    if (biased == 0 && m == 0) return;  // ±0
    int e = -1074;
    if (biased != 0) {
      m |= std::uint64_t{1} << 52;
      e = biased - 1075;
    }
    const int tz = std::countr_zero(m);  // a float32 sum has its low bits zero: shift them out
    add_shifted(m >> tz, e + tz - Shape::kLsb, (bits >> 63) != 0);
  }

  void add(const ExactSum& o) {
    std::uint64_t carry = 0;
    for (int i = 0; i < kLimbs; ++i) {
      const U128 s = U128{limb_[i]} + o.limb_[i] + carry;
      limb_[i] = static_cast<std::uint64_t>(s);
      carry = static_cast<std::uint64_t>(s >> 64);
    }
  }

  bool is_zero() const {
    return std::all_of(limb_.begin(), limb_.end(), [](std::uint64_t l) { return l == 0; });
  }
  bool is_negative() const { return (limb_[kLimbs - 1] >> 63) != 0; }

  // The sum divided by n ≥ 1, correctly rounded to T (to nearest, ties to even), the
  // subnormal range included; ±0 (the sum's sign) when the quotient rounds to zero. The
  // quotient cannot round past the largest finite T when the sum is one of at most n values.
  T round_div(std::uint64_t n) const {
    Limbs a = magnitude();
    std::uint64_t r = 0;  // long division, most significant limb first
    for (int i = kLimbs - 1; i >= 0; --i) {
      const U128 cur = (U128{r} << 64) | a[i];
      a[i] = static_cast<std::uint64_t>(cur / n);
      r = static_cast<std::uint64_t>(cur % n);
    }
    // a = floor(|sum| / n) in units of 2^kLsb, r the remainder. Keep kDigits bits (fewer in
    // the subnormal range, whose unit is 2^kLsb itself) and round on what lies below them.
    const int drop = std::max(0, bit_length(a) - Shape::kDigits);
    std::uint64_t keep = bits_at(a, drop, Shape::kDigits);
    bool up;
    if (drop == 0) {
      up = r > n - r || (r == n - r && (keep & 1) != 0);  // r/n against 1/2, no overflow
    } else {
      const bool half = bits_at(a, drop - 1, 1) != 0;
      const bool below = r != 0 || any_below(a, drop - 1);
      up = half && (below || (keep & 1) != 0);
    }
    keep += up ? 1 : 0;
    const T v = std::ldexp(static_cast<T>(keep), Shape::kLsb + drop);  // keep ≤ 2^kDigits: exact
    return is_negative() ? -v : v;
  }

  // The sum as one double, when it is exactly one.
  std::optional<double> as_double() const {
    const Limbs a = magnitude();
    const int top = bit_length(a);
    if (top == 0) return 0.0;
    int low = 0;
    while (a[low / 64] == 0) low += 64;
    low += std::countr_zero(a[low / 64]);
    if (top - low > 53 || top + Shape::kLsb > 1024) return std::nullopt;
    const double v = std::ldexp(static_cast<double>(bits_at(a, low, top - low)), Shape::kLsb + low);
    return is_negative() ? -v : v;
  }

 private:
  // += or −= m · 2^pos (units of 2^kLsb), m < 2^53.
  void add_shifted(std::uint64_t m, int pos, bool negative) {
    const int i = pos / 64;
    const U128 v = U128{m} << (pos % 64);
    const std::uint64_t part[2] = {static_cast<std::uint64_t>(v), static_cast<std::uint64_t>(v >> 64)};
    std::uint64_t carry = 0;
    for (int j = i; j < kLimbs; ++j) {
      const std::uint64_t p = j - i < 2 ? part[j - i] : 0;
      if (j - i >= 2 && carry == 0) break;
      const std::uint64_t old = limb_[j];
      if (!negative) {
        const U128 s = U128{old} + p + carry;
        limb_[j] = static_cast<std::uint64_t>(s);
        carry = static_cast<std::uint64_t>(s >> 64);
      } else {
        const U128 sub = U128{p} + carry;
        limb_[j] = old - static_cast<std::uint64_t>(sub);
        carry = U128{old} < sub ? 1 : 0;  // borrow
      }
    }
  }

  Limbs magnitude() const {
    Limbs a = limb_;
    if (is_negative()) {
      std::uint64_t carry = 1;
      for (std::uint64_t& l : a) {
        l = ~l + carry;
        carry = (carry != 0 && l == 0) ? 1 : 0;
      }
    }
    return a;
  }

  static int bit_length(const Limbs& a) {
    for (int i = kLimbs - 1; i >= 0; --i) {
      if (a[i] != 0) return 64 * i + std::bit_width(a[i]);
    }
    return 0;
  }
  // Bits [pos, pos + count) of a, count ≤ 64.
  static std::uint64_t bits_at(const Limbs& a, int pos, int count) {
    const int i = pos / 64, s = pos % 64;
    U128 w = a[i];
    if (i + 1 < kLimbs) w |= U128{a[i + 1]} << 64;
    const std::uint64_t v = static_cast<std::uint64_t>(w >> s);
    return count == 64 ? v : v & ((std::uint64_t{1} << count) - 1);
  }
  // Any bit below position pos set?
  static bool any_below(const Limbs& a, int pos) {
    const int i = pos / 64;
    for (int j = 0; j < i; ++j) {
      if (a[j] != 0) return true;
    }
    return (a[i] & ((std::uint64_t{1} << (pos % 64)) - 1)) != 0;
  }

  Limbs limb_{};
};

}  // namespace brickfmt::detail
