// The float mean of spec/FORMAT.md §10.1 for --check-levels, written apart from the library's
// builder: the exact sum of a footprint's finite values as an integer times a power of two
// (__int128 while it fits, a GMP integer beyond), divided by the voxel count and rounded once,
// to nearest with ties to even, subnormals included, by integer arithmetic. Specials by §10.3:
// any NaN, or +Inf with −Inf, gives NaN; an infinity gives itself; an exact zero is −0 only
// when every value was −0.
//
//   FootprintMean<float> m;
//   for (float v : footprint) m.add(v);
//   float want = m.mean(footprint_count);
#pragma once

#include <gmpxx.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>

namespace brickinspect {

template <class T>
class FootprintMean {
  __extension__ typedef __int128 I128;
  __extension__ typedef unsigned __int128 U128;
  static constexpr int kDigits = std::numeric_limits<T>::digits;               // 24, 53
  static constexpr int kLsb = std::numeric_limits<T>::min_exponent - kDigits;  // −149, −1074: the subnormal unit
  static constexpr int kFastBits = 124;  // |m_| stays below 2^124: room for one more 54-bit term

 public:
  void add(T v) {
    if (std::isnan(v)) {
      nan_ = true;
      return;
    }
    if (std::isinf(v)) {
      (v > 0 ? pos_inf_ : neg_inf_) = true;
      return;
    }
    if (!(v == 0 && std::signbit(v))) all_neg_zero_ = false;
    if (v == 0) return;
    // v = ±m · 2^e with m odd.
    int e = 0;
    const double f = std::frexp(static_cast<double>(v), &e);
    auto m = static_cast<std::int64_t>(std::ldexp(f, 53));
    e -= 53;
    const int tz = std::countr_zero(static_cast<std::uint64_t>(m < 0 ? -m : m));
    m >>= tz;
    e += tz;
    if (!big_ && m_ == 0) {
      m_ = m;
      e_ = e;
      return;
    }
    if (!big_) {
      const int lo = std::min(e, e_);
      if (bits(m_) + (e_ - lo) <= kFastBits && 54 + (e - lo) <= kFastBits) {
        m_ = (m_ << (e_ - lo)) + (static_cast<I128>(m) << (e - lo));
        e_ = lo;
        normalise();
        return;
      }
      big_ = std::make_unique<mpz_class>(to_mpz(m_));
      mpz_mul_2exp(big_->get_mpz_t(), big_->get_mpz_t(), static_cast<mp_bitcnt_t>(e_ - kLsb));
      m_ = 0;
    }
    mpz_class term(static_cast<long>(m));
    mpz_mul_2exp(term.get_mpz_t(), term.get_mpz_t(), static_cast<mp_bitcnt_t>(e - kLsb));
    *big_ += term;
  }

  // The correctly rounded mean when the footprint holds `count` values.
  T mean(std::uint64_t count) const {
    if (nan_ || (pos_inf_ && neg_inf_)) return std::numeric_limits<T>::quiet_NaN();
    if (pos_inf_) return std::numeric_limits<T>::infinity();
    if (neg_inf_) return -std::numeric_limits<T>::infinity();
    const bool zero = big_ ? *big_ == 0 : m_ == 0;
    if (zero) return all_neg_zero_ ? T(-0.0) : T(0.0);
    // Q + R/count = |sum| · 2^s / count with Q of at least kDigits + 2 bits; the mean is
    // (Q + R/count) · 2^(E − s), E the exponent of the sum's unit.
    const int nbits = std::bit_width(count);
    U128 q = 0;
    bool sticky = false;
    int lsb = 0;  // exponent of q's unit
    if (!big_) {
      const U128 a = m_ < 0 ? static_cast<U128>(-m_) : static_cast<U128>(m_);
      const int s = std::max(0, kDigits + 2 + nbits - bits(m_));  // a << s < 2^(kDigits + 2 + 64): fits
      q = (a << s) / count;
      sticky = (a << s) % count != 0;
      lsb = e_ - s;
    } else {
      mpz_class a = abs(*big_);
      const int s = std::max(0, kDigits + 2 + nbits - static_cast<int>(mpz_sizeinbase(a.get_mpz_t(), 2)));
      mpz_mul_2exp(a.get_mpz_t(), a.get_mpz_t(), static_cast<mp_bitcnt_t>(s));
      mpz_class r;
      mpz_fdiv_qr_ui(a.get_mpz_t(), r.get_mpz_t(), a.get_mpz_t(), count);
      sticky = r != 0;
      lsb = kLsb - s;
      // Keep the top 120 bits of the quotient; what lies below joins the sticky bit.
      const int width = static_cast<int>(mpz_sizeinbase(a.get_mpz_t(), 2));
      if (width > 120) {
        const int cut = width - 120;
        sticky = sticky || mpz_scan1(a.get_mpz_t(), 0) < static_cast<mp_bitcnt_t>(cut);
        mpz_fdiv_q_2exp(a.get_mpz_t(), a.get_mpz_t(), static_cast<mp_bitcnt_t>(cut));
        lsb += cut;
      }
      q = (static_cast<U128>(mpz_getlimbn(a.get_mpz_t(), 1)) << 64) | mpz_getlimbn(a.get_mpz_t(), 0);
    }
    // Round q · 2^lsb (plus the sticky part) to kDigits bits, or to the subnormal unit.
    const int width = static_cast<int>(bit_width_u128(q));
    const int unit = std::max(lsb + width - kDigits, kLsb);
    const int drop = unit - lsb;  // ≥ 2: q has at least kDigits + 2 bits, or lies below the unit
    U128 keep = drop >= 128 ? 0 : q >> drop;
    const U128 rest = drop >= 128 ? q : q & ((U128{1} << drop) - 1);
    const U128 half = drop > 128 ? 0 : U128{1} << (drop - 1);
    if (drop <= 128 && (rest > half || (rest == half && (sticky || (keep & 1) != 0)))) ++keep;
    const T magnitude = std::ldexp(static_cast<T>(static_cast<std::uint64_t>(keep)), unit);  // keep ≤ 2^kDigits
    return negative() ? -magnitude : magnitude;
  }

 private:
  bool negative() const { return big_ ? *big_ < 0 : m_ < 0; }
  static int bit_width_u128(U128 v) {
    const auto hi = static_cast<std::uint64_t>(v >> 64);
    return hi ? 64 + std::bit_width(hi) : std::bit_width(static_cast<std::uint64_t>(v));
  }
  static int bits(I128 v) { return bit_width_u128(v < 0 ? static_cast<U128>(-v) : static_cast<U128>(v)); }
  static mpz_class to_mpz(I128 v) {
    const U128 a = v < 0 ? static_cast<U128>(-v) : static_cast<U128>(v);
    mpz_class z(static_cast<unsigned long>(a >> 64));
    mpz_mul_2exp(z.get_mpz_t(), z.get_mpz_t(), 64);
    z += static_cast<unsigned long>(a);
    return v < 0 ? mpz_class(-z) : z;
  }
  // The sum's unit as large as it can be: keeps m_ narrow (integers stored as floats stay tiny).
  void normalise() {
    if (m_ == 0) return;
    const U128 a = m_ < 0 ? static_cast<U128>(-m_) : static_cast<U128>(m_);
    const auto lo = static_cast<std::uint64_t>(a);
    const int tz = lo ? std::countr_zero(lo) : 64 + std::countr_zero(static_cast<std::uint64_t>(a >> 64));
    m_ >>= tz;
    e_ += tz;
  }

  I128 m_ = 0;  // the sum is m_ · 2^e_ ...
  int e_ = 0;
  std::unique_ptr<mpz_class> big_;  // ... or *big_ · 2^kLsb once that no longer fits
  bool nan_ = false, pos_inf_ = false, neg_inf_ = false, all_neg_zero_ = true;
};

}  // namespace brickinspect
