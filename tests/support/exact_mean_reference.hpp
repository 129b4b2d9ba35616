// The float mean of spec/FORMAT.md §10.1 computed independently of the library: the exact
// footprint sum as a GMP integer (in units of the smallest subnormal), the
// mean as a GMP rational, and its one rounding by MPFR with IEEE subnormals emulated as
// MPFR's manual describes (mpfr_subnormalize). Specials by §10.3's rules.
//
//   ReferenceMean<float> m;
//   for (float v : footprint) m.add(v);
//   float want = m.mean();
#pragma once

#include <gmpxx.h>
#include <mpfr.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace brickfmt::testing {

template <class T>
class ReferenceMean {
  static_assert(std::is_floating_point_v<T>);

 public:
  void add(T v) {
    ++count_;
    if (std::isnan(v)) {
      nan_ = true;
    } else if (std::isinf(v)) {
      (v > 0 ? pos_inf_ : neg_inf_) = true;
    } else {
      if (!(v == 0 && std::signbit(v))) all_neg_zero_ = false;
      if (v == 0) return;
      int e = 0;
      const double m = std::frexp(static_cast<double>(v), &e);  // v = m · 2^e, 0.5 ≤ |m| < 1
      // v = (m · 2^53) · 2^(e − 53), m · 2^53 an integer of at most 53 bits; in units of
      // 2^-kUnitBits the shift is negative only for subnormals, whose low bits are 0.
      long mantissa = static_cast<long>(std::ldexp(m, 53));
      const int shift = e - 53 + kUnitBits;
      if (shift < 0) mantissa /= (1L << -shift);  // exact
      static thread_local mpz_class term;         // scratch: no allocation per value
      mpz_set_si(term.get_mpz_t(), mantissa);
      if (shift > 0) mpz_mul_2exp(term.get_mpz_t(), term.get_mpz_t(), static_cast<mp_bitcnt_t>(shift));
      sum_ += term;
    }
  }
  void add(const ReferenceMean& o) {
    count_ += o.count_;
    nan_ |= o.nan_;
    pos_inf_ |= o.pos_inf_;
    neg_inf_ |= o.neg_inf_;
    all_neg_zero_ &= o.all_neg_zero_;
    sum_ += o.sum_;
  }
  std::uint64_t count() const { return count_; }

  // The correctly rounded (to nearest, ties to even) mean; NaN, ±Inf and ±0 by §10.3.
  T mean() const { return mean_over(count_); }
  // The same for the sum divided by n instead of the count of values added.
  T mean_over(std::uint64_t n) const {
    if (nan_ || (pos_inf_ && neg_inf_)) return std::numeric_limits<T>::quiet_NaN();
    if (pos_inf_) return std::numeric_limits<T>::infinity();
    if (neg_inf_) return -std::numeric_limits<T>::infinity();
    if (sum_ == 0) return all_neg_zero_ ? T(-0.0) : T(0.0);
    mpz_class den(static_cast<unsigned long>(n));
    mpz_mul_2exp(den.get_mpz_t(), den.get_mpz_t(), kUnitBits);
    mpq_class q(sum_, den);
    q.canonicalize();
    return round_rational(q);
  }

  // q rounded to T, to nearest, ties to even, the subnormal range included.
  static T round_rational(const mpq_class& q) {
    constexpr bool kFloat = std::is_same_v<T, float>;
    const mpfr_exp_t emin = mpfr_get_emin(), emax = mpfr_get_emax();
    mpfr_set_emin(kFloat ? -148 : -1073);  // MPFR exponents: x = 0.1b… · 2^e
    mpfr_set_emax(kFloat ? 128 : 1024);
    mpfr_t x;
    mpfr_init2(x, kFloat ? 24 : 53);
    int t = mpfr_set_q(x, q.get_mpq_t(), MPFR_RNDN);
    t = mpfr_check_range(x, t, MPFR_RNDN);
    mpfr_subnormalize(x, t, MPFR_RNDN);
    T r;
    if constexpr (kFloat)
      r = mpfr_get_flt(x, MPFR_RNDN);
    else
      r = mpfr_get_d(x, MPFR_RNDN);
    mpfr_clear(x);
    mpfr_set_emin(emin);
    mpfr_set_emax(emax);
    return r;
  }

 private:
  // Units of the type's smallest subnormal: every value, and every sum, is a whole number of them.
  static constexpr int kUnitBits = std::is_same_v<T, float> ? 149 : 1074;
  mpz_class sum_;
  std::uint64_t count_ = 0;
  bool nan_ = false, pos_inf_ = false, neg_inf_ = false, all_neg_zero_ = true;
};

// Distance in units in the last place between two finite values of T of the same sign
// class (ordered by their bit patterns), for error reports; 0 when bit-identical.
template <class T>
std::uint64_t ulp_distance(T a, T b) {
  using U = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
  auto key = [](T v) {
    const U bits = std::bit_cast<U>(v);
    const U sign = U(1) << (sizeof(U) * 8 - 1);
    return (bits & sign) ? U(~bits) : U(bits | sign);
  };
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b) ? 0 : std::numeric_limits<U>::max();
  if (a == 0 && b == 0) return std::signbit(a) == std::signbit(b) ? 0 : 1;
  const U ka = key(a), kb = key(b);
  return ka > kb ? ka - kb : kb - ka;
}

}  // namespace brickfmt::testing
