// Exact float means (spec/FORMAT.md §10.1): each coarse voxel is the correctly rounded mean
// of the finite values of its level-0 footprint. The cascade carries every voxel's footprint
// sum from level to level, and that sum must stay exact, since no level can go back to level 0.
//
// Fast path: a float32 sum is a double, a float64 sum an unevaluated pair of doubles
// (hi + lo); each addition is checked to be exact (TwoSum and inexactness() below), which
// it is for ordinary data. A sum that fails the check is recomputed from the same operands in
// the exact accumulator (exact_float_sum.hpp); if the exact result fits the fast form again it
// goes back there, else it stays in a per-row pool and the slot holds a marker NaN with its
// index. NaN, ±Inf and the sign of zero are decided by the slow path (spec §10.3): a slot is
// never NaN or infinite from a fast addition.
//
// Rounding: a power-of-two count (every voxel not cut short at the volume's edge) scales
// exactly, so the one IEEE conversion is the correct rounding; other counts use a division
// whose error bound proves the rounding, or the exact accumulator when it cannot.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <type_traits>
#include <vector>

#include "builder/exact_float_sum.hpp"

namespace brickfmt::detail {

// A float64 footprint sum: hi + lo exactly (not normalised).
struct DoubleDouble {
  double hi = 0, lo = 0;
};

template <class T>
struct FloatSlotOf {
  using type = double;
};
template <>
struct FloatSlotOf<double> {
  using type = DoubleDouble;
};
template <class T>
using FloatSlot = typename FloatSlotOf<T>::type;

template <class T>
using SumPool = std::vector<ExactSum<T>>;  // the exact sums of one row of slots

// Slot markers: a quiet NaN with payload bit 50 set and the pool index below it. The slow path
// writes NaN results as the default quiet NaN (payload 0), so the two never meet.
constexpr std::uint64_t kMarkerBits = 0x7FFC000000000000ull;
inline bool is_marker(double v) { return (std::bit_cast<std::uint64_t>(v) >> 50) == (kMarkerBits >> 50); }
inline std::size_t marker_index(double v) {
  return static_cast<std::size_t>(std::bit_cast<std::uint64_t>(v) & ((std::uint64_t{1} << 50) - 1));
}
inline double make_marker(std::size_t index) { return std::bit_cast<double>(kMarkerBits | index); }

inline double slot_head(double s) { return s; }
inline double slot_head(const DoubleDouble& s) { return s.hi; }

// How far s = RN(a + b) is from exact: 0 exactly when nothing was lost, else > 0 or NaN
// (also for NaN and ±Inf operands). With |a| ≥ |b| Fast2Sum makes s − a exact, so it equals b
// only if the sum was exact, and a difference of two doubles is never rounded to zero; the
// second term covers |b| > |a|. Pure arithmetic, so that GCC vectorizes the loops using it.
[[gnu::always_inline]] inline double inexactness(double s, double a, double b) {
  return std::fabs((s - a) - b) + std::fabs((s - b) - a);
}

// The fast sums are always inlined: the row loops vectorise only so.
// A fast sum, float32: a double; err stays 0 while every addition was exact. A non-finite
// start (NaN, ±Inf, a marker: pool indices belong to their own row) sets it too, so that even
// a single operand goes through the slow path.
struct FastSum32 {
  double s;
  double err;
  explicit FastSum32(double x) : s(x), err(x - x) {}
  [[gnu::always_inline]] void add(double x) {
    const double t = s + x;
    err += inexactness(t, s, x);
    s = t;
  }
  [[gnu::always_inline]] void add_to_single(double x) { add(x); }
  bool exact() const { return err == 0; }
  double slot() const { return s; }
};

// A fast sum, float64: hi + lo with TwoSum (hi gathers the rounded sum, lo its exact errors);
// err stays 0 while lo's own additions were exact.
struct FastSum64 {
  double h, l = 0;
  double err;
  explicit FastSum64(double x) : h(x), err(x - x) {}
  explicit FastSum64(const DoubleDouble& x) : h(x.hi), l(x.lo), err(x.hi - x.hi) {}
  [[gnu::always_inline]] void add(double x) {
    const double s = h + x, bv = s - h, e = (h - (s - bv)) + (x - bv);
    const double t = l + e;
    err += inexactness(t, l, e);
    h = s;
    l = t;
  }
  // add(x) when lo is still 0: the TwoSum error is lo, with nothing to check.
  [[gnu::always_inline]] void add_to_single(double x) {
    const double s = h + x, bv = s - h, e = (h - (s - bv)) + (x - bv);
    err += e - e;  // NaN when something was not finite
    h = s;
    l = e;
  }
  [[gnu::always_inline]] void add(const DoubleDouble& x) {
    add(x.hi);
    const double t = l + x.lo;
    err += inexactness(t, l, x.lo);
    l = t;
  }
  bool exact() const { return err == 0; }
  DoubleDouble slot() const { return {h, l}; }
};

template <class T>
using FastSum = std::conditional_t<std::is_same_v<T, float>, FastSum32, FastSum64>;

// The exact combination of a few operands, with the specials of §10.3: any NaN, or +Inf with
// −Inf, gives NaN; else an infinity gives itself; an exact zero is −0 only when every value
// of the footprint is −0.
template <class T>
class SlowSum {
 public:
  using Slot = FloatSlot<T>;

  void add_value(double x) {
    if (std::isnan(x)) {
      nan_ = true;
    } else if (std::isinf(x)) {
      (x > 0 ? pos_inf_ : neg_inf_) = true;
    } else {
      if (!(x == 0 && std::signbit(x))) all_neg_zero_ = false;
      sum_.add(x);
    }
  }
  void add_slot(double s, const SumPool<T>* pool) {
    if (is_marker(s)) {
      all_neg_zero_ = false;
      sum_.add((*pool)[marker_index(s)]);
    } else {
      add_value(s);
    }
  }
  void add_slot(const DoubleDouble& s, const SumPool<T>* pool) {
    add_slot(s.hi, pool);
    if (!is_marker(s.hi) && std::isfinite(s.hi) && s.lo != 0) {
      all_neg_zero_ = false;
      sum_.add(s.lo);
    }
  }

  // The combined slot; an exact sum that fits no fast form goes into `pool` (into entry
  // `reuse` when that is not SIZE_MAX: the voxel's own earlier entry).
  Slot finish(SumPool<T>& pool, std::size_t reuse) const {
    if (nan_ || (pos_inf_ && neg_inf_)) return to_slot(std::numeric_limits<double>::quiet_NaN());
    if (pos_inf_) return to_slot(std::numeric_limits<double>::infinity());
    if (neg_inf_) return to_slot(-std::numeric_limits<double>::infinity());
    if (sum_.is_zero()) return to_slot(all_neg_zero_ ? -0.0 : 0.0);
    if (auto fast = fast_form()) return *fast;
    std::size_t index = reuse;
    if (index == SIZE_MAX) {
      index = pool.size();
      pool.push_back(sum_);
    } else {
      pool[index] = sum_;
    }
    return to_slot(make_marker(index));
  }

 private:
  static Slot to_slot(double v) {
    if constexpr (std::is_same_v<T, float>)
      return v;
    else
      return DoubleDouble{v, 0};
  }
  std::optional<Slot> fast_form() const {
    if constexpr (std::is_same_v<T, float>) {
      return sum_.as_double();
    } else {
      if (auto one = sum_.as_double()) return DoubleDouble{*one, 0};
      const double hi = sum_.round_div(1);
      if (!std::isfinite(hi)) return std::nullopt;
      ExactSum<T> rest = sum_;
      rest.add(-hi);
      if (auto lo = rest.as_double()) return DoubleDouble{hi, *lo};
      return std::nullopt;
    }
  }

  ExactSum<T> sum_;
  bool nan_ = false, pos_inf_ = false, neg_inf_ = false, all_neg_zero_ = true;
};

// Where the children of one output row come from: a row of level-0 values (pool == nullptr)
// or a row of the finer level's slots and that row's pool.
template <class In, class T>
struct MeanRowInput {
  const In* values;
  const SumPool<T>* pool;
};

// The (up to 4) operands of one output voxel from one plane: indices into row 0 / row 1.
struct ChildIndices {
  std::size_t index[4];
  bool second_row[4];
  int count;
};

template <class T>
class FloatMeanRows {
 public:
  using Slot = FloatSlot<T>;
  using Pool = SumPool<T>;

  // out (one row of the next level's pending plane, mx·comps slots) = (first) or += the x/y
  // sums of input rows in0 and in1 (in1 is the second child row; pass in0 again when the
  // output row has a single child row). nx: input voxels per row. err: mx·comps doubles of
  // scratch.
  template <class In>
  static void accumulate(MeanRowInput<In, T> in0, MeanRowInput<In, T> in1, bool two_rows, std::uint64_t nx,
                         std::uint64_t mx, bool hx, std::uint32_t comps, Slot* out, Pool& pool, bool first,
                         double* err) {
    if (first) pool.clear();
    std::uint64_t xo = 0;
    if (comps <= 4) {
      // Every output voxel with its full set of children in x goes through the vectorised
      // kernel; only the last one of an odd row is left to the loop below.
      const std::uint64_t groups = hx ? nx / 2 : mx;
      add_children(in0.values, in1.values, out, err, groups, comps, hx, two_rows, first);
      const std::uint64_t n = groups * comps;
      if (any_inexact(err, n)) {
        for (std::uint64_t i = 0; i < n; ++i) {
          if (err[i] == 0) continue;
          const std::size_t a = hx ? (i / comps) * 2 * comps + i % comps : i;
          ChildIndices ch{};
          for (int r = 0; r < (two_rows ? 2 : 1); ++r) {
            for (int dx = 0; dx < (hx ? 2 : 1); ++dx) {
              ch.index[ch.count] = a + dx * comps;
              ch.second_row[ch.count++] = r == 1;
            }
          }
          combine_slow(in0, in1, ch, out[i], pool, first, mx * comps);
        }
      }
      xo = groups;
    }
    for (; xo < mx; ++xo) {
      const std::uint64_t x0 = hx ? 2 * xo : xo;
      const std::uint64_t xn = (hx && x0 + 1 < nx) ? 2 : 1;
      for (std::uint32_t c = 0; c < comps; ++c) {
        ChildIndices ch{};
        for (int r = 0; r < (two_rows ? 2 : 1); ++r) {
          for (std::uint64_t dx = 0; dx < xn; ++dx) {
            ch.index[ch.count] = (x0 + dx) * comps + c;
            ch.second_row[ch.count++] = r == 1;
          }
        }
        Slot& o = out[xo * comps + c];
        if (!combine_fast(in0, in1, ch, o, first)) combine_slow(in0, in1, ch, o, pool, first, mx * comps);
      }
    }
  }

  // One output row of means: out[x·comps + c] from sums[...], the voxel's level-0 count being
  // cyz · footprint_extent(x, fx, n0x).
  static void round(const Slot* sums, const Pool& pool, T* out, std::uint64_t mx, std::uint32_t comps,
                    std::uint64_t cyz, std::uint64_t fx, std::uint64_t n0x) {
    std::uint64_t x = 0;
    const std::uint64_t full = std::min(mx, n0x / fx);  // voxels whose x extent is fx
    const std::uint64_t count = cyz * fx;
    if ((count & (count - 1)) == 0) {  // not std::has_single_bit: that calls libgcc's popcount here
      const std::size_t n = full * comps;
      const double scale = std::ldexp(1.0, -std::countr_zero(count));
      const bool fix = round_pow2(sums, out, n, scale);
      if (fix || !pool.empty()) {
        for (std::size_t i = 0; i < n; ++i) {
          if (needs_exact_pow2(sums[i], scale)) out[i] = round_exact(sums[i], pool, count);
        }
      }
      x = full;
    }
    for (; x < mx; ++x) {
      const std::uint64_t n = cyz * footprint_extent_of(x, fx, n0x);
      for (std::uint32_t c = 0; c < comps; ++c) out[x * comps + c] = round_one(sums[x * comps + c], pool, n);
    }
  }

  // The correctly rounded sum / n of one slot (any count).
  static T round_one(const Slot& s, const Pool& pool, std::uint64_t n) {
    const double head = slot_head(s);
    if (is_marker(head) || !std::isfinite(head)) return round_exact(s, pool, n);
    if ((n & (n - 1)) == 0) {
      const double scale = std::ldexp(1.0, -std::countr_zero(n));
      if (!needs_exact_pow2(s, scale)) return scaled(s, scale);
      return round_exact(s, pool, n);
    }
    if constexpr (std::is_same_v<T, float>) {
      // q = RN(s / n) is within 2^-53·|q| of the mean; converting q to float rounds the mean
      // correctly unless a float rounding boundary (a midpoint) lies within that distance.
      const double q = s / static_cast<double>(n);
      const float r = static_cast<float>(q);
      const double rd = r;
      const double gap = q >= rd ? static_cast<double>(std::nextafter(r, std::numeric_limits<float>::infinity())) - rd
                                 : rd - static_cast<double>(std::nextafter(r, -std::numeric_limits<float>::infinity()));
      if (std::fabs(std::fabs(q - rd) - gap / 2) > 0x1p-52 * std::fabs(q)) return r;
      return round_exact(s, pool, n);
    } else {
      // S = hi + lo. H = RN(S) and its tail t exactly (TwoSum); q1 = RN(H / n), whose remainder
      // H − q1·n is exact (fma); the mean is q1 + (remainder + t) / n, approximated by q1 + c
      // within 2^-50 of an ulp; r = RN(q1 + c) is the correct rounding unless q1 + c lies that
      // close to the midpoint between r and a neighbour.
      const double H = s.hi + s.lo, bv = H - s.hi, t = (s.hi - (H - bv)) + (s.lo - bv);
      const double nd = static_cast<double>(n);
      const double q1 = H / nd;
      // Near the subnormal range the absolute rounding errors would swamp the margin.
      if (!std::isfinite(H) || !(std::fabs(q1) >= 0x1p-960)) return round_exact(s, pool, n);
      const double rem = std::fma(-q1, nd, H);
      const double c = (rem + t) / nd;
      const double r = q1 + c;
      const double d = (q1 - r) + c;  // q1 − r is exact: adjacent doubles
      const double gap = d >= 0 ? std::nextafter(r, std::numeric_limits<double>::infinity()) - r
                                : r - std::nextafter(r, -std::numeric_limits<double>::infinity());
      if (std::fabs(std::fabs(d) - gap / 2) > 0x1p-45 * gap) return r;
      return round_exact(s, pool, n);
    }
  }

 private:
  static std::uint64_t footprint_extent_of(std::uint64_t i, std::uint64_t f, std::uint64_t n0) {
    const std::uint64_t begin = i * f;
    return (begin + f < n0 ? begin + f : n0) - begin;
  }

  static double load(const float* v, std::size_t i) { return v[i]; }
  static double load(const double* v, std::size_t i) { return v[i]; }
  static DoubleDouble load(const DoubleDouble* v, std::size_t i) { return v[i]; }

  template <class In>
  static bool combine_fast(const MeanRowInput<In, T>& in0, const MeanRowInput<In, T>& in1, const ChildIndices& ch,
                           Slot& out, bool first) {
    auto at = [&](int j) { return load((ch.second_row[j] ? in1 : in0).values, ch.index[j]); };
    FastSum<T> acc(at(0));
    for (int j = 1; j < ch.count; ++j) acc.add(at(j));
    if (!first) {
      FastSum<T> total(out);
      total.add(acc.slot());
      total.err += acc.err;
      acc = total;
    }
    if (!acc.exact()) return false;
    out = acc.slot();
    return true;
  }

  template <class In>
  static void combine_slow(const MeanRowInput<In, T>& in0, const MeanRowInput<In, T>& in1, const ChildIndices& ch,
                           Slot& out, Pool& pool, bool first, std::size_t row_slots) {
    // At most one entry per slot and plane: reserving the row once bounds the pool's memory
    // (build_plan.cpp counts it) without the doubling of a growing vector.
    if (pool.capacity() == 0) pool.reserve(row_slots);
    SlowSum<T> acc;
    std::size_t reuse = SIZE_MAX;
    if (!first) {
      acc.add_slot(out, &pool);
      if (is_marker(slot_head(out))) reuse = marker_index(slot_head(out));
    }
    for (int j = 0; j < ch.count; ++j) {
      const MeanRowInput<In, T>& in = ch.second_row[j] ? in1 : in0;
      if constexpr (std::is_same_v<In, T>)
        acc.add_value(in.values[ch.index[j]]);
      else
        acc.add_slot(in.values[ch.index[j]], in.pool);
    }
    out = acc.finish(pool, reuse);
  }

  // The kernel: out[i] = (or +=) the sum of the children of output slot i, each addition
  // checked; err[i] = 0 when all were exact, else out[i] keeps its value for the slow path.
  // With x halved, slot i = group · C + c has the children a and a + C of each child row,
  // a = 2 · group · C + c (one instantiation per component count C); without, just a = i.
  // Vectorised by GCC: no branches, no bools.
  template <class In>
  static void add_children(const In* r0, const In* r1, Slot* out, double* err, std::uint64_t groups,
                           std::uint32_t comps, bool hx, bool two_rows, bool first) {
    if (!hx) {  // one child per row and slot, whatever C
      if (two_rows)
        return first ? add_children_of<true, 1, false, true>(r0, r1, out, err, groups * comps)
                     : add_children_of<false, 1, false, true>(r0, r1, out, err, groups * comps);
      return first ? add_children_of<true, 1, false, false>(r0, r1, out, err, groups * comps)
                   : add_children_of<false, 1, false, false>(r0, r1, out, err, groups * comps);
    }
    if (two_rows) return add_pairs<true>(r0, r1, out, err, groups, comps, first);
    return add_pairs<false>(r0, r1, out, err, groups, comps, first);
  }
  template <bool kTwoRows, class In>
  static void add_pairs(const In* r0, const In* r1, Slot* out, double* err, std::uint64_t groups, std::uint32_t comps,
                        bool first) {
    switch (comps * 2 + (first ? 1 : 0)) {
      case 2:
        return add_children_of<false, 1, true, kTwoRows>(r0, r1, out, err, groups);
      case 3:
        return add_children_of<true, 1, true, kTwoRows>(r0, r1, out, err, groups);
      case 4:
        return add_children_of<false, 2, true, kTwoRows>(r0, r1, out, err, groups);
      case 5:
        return add_children_of<true, 2, true, kTwoRows>(r0, r1, out, err, groups);
      case 6:
        return add_children_of<false, 3, true, kTwoRows>(r0, r1, out, err, groups);
      case 7:
        return add_children_of<true, 3, true, kTwoRows>(r0, r1, out, err, groups);
      case 8:
        return add_children_of<false, 4, true, kTwoRows>(r0, r1, out, err, groups);
      default:
        return add_children_of<true, 4, true, kTwoRows>(r0, r1, out, err, groups);
    }
  }
  template <bool kFirst, std::uint32_t C, bool kPairX, bool kTwoRows, class In>
  static void add_children_of(const In* __restrict r0, const In* __restrict r1, Slot* __restrict out,
                              double* __restrict err, std::uint64_t groups) {
    for (std::uint64_t g = 0; g < groups; ++g) {
      for (std::uint32_t c = 0; c < C; ++c) {
        const std::size_t i = g * C + c, a = (kPairX ? 2 : 1) * g * C + c;
        FastSum<T> acc(load(r0, a));
        // The second operand may use add_to_single (lo still 0) when the first was a value.
        auto second = [&](const In& v) {
          if constexpr (std::is_same_v<In, DoubleDouble>)
            acc.add(v);
          else
            acc.add_to_single(v);
        };
        if constexpr (kPairX) {
          second(load(r0, a + C));
          if constexpr (kTwoRows) {
            acc.add(load(r1, a));
            acc.add(load(r1, a + C));
          }
        } else if constexpr (kTwoRows) {
          second(load(r1, a));
        }
        if constexpr (!kFirst) {
          const Slot old = out[i];
          FastSum<T> total(old);
          total.add(acc.slot());
          total.err += acc.err;
          acc = total;
          out[i] = pick(acc.err == 0, acc.slot(), old);
        } else {
          out[i] = acc.slot();
        }
        err[i] = acc.err;
      }
    }
  }

  // c ? a : b, field by field (which GCC turns into vector blends).
  static double pick(bool c, double a, double b) { return c ? a : b; }
  static DoubleDouble pick(bool c, const DoubleDouble& a, const DoubleDouble& b) {
    return {c ? a.hi : b.hi, c ? a.lo : b.lo};
  }

  // Any element of err[0, n) not +0 (a positive value or a NaN)?
  static bool any_inexact(const double* __restrict err, std::uint64_t n) {
    std::uint64_t bits = 0;
    for (std::uint64_t i = 0; i < n; ++i) bits |= std::bit_cast<std::uint64_t>(err[i]);
    return bits != 0;
  }

  static T scaled(const Slot& s, double scale) {
    if constexpr (std::is_same_v<T, float>) {
      return static_cast<float>(s * scale);  // exact scaling (s ≥ 2^-149, scale ≥ 2^-52), one rounding
    } else {
      return (s.lo == 0 ? s.hi : s.hi + s.lo) * scale;  // RN(hi + lo) keeps −0; exact scaling
    }
  }
  // The pow2 fast path is wrong only for markers, for a float64 sum whose RN(hi + lo)
  // overflows, and for float64 means near the subnormal range (where scaling would round).
  static bool needs_exact_pow2(const Slot& s, double scale) {
    if constexpr (std::is_same_v<T, float>) {
      (void)scale;
      return is_marker(s);
    } else {
      if (is_marker(s.hi)) return true;
      if (!std::isfinite(s.hi)) return false;
      const double v = (s.lo == 0 ? s.hi : s.hi + s.lo) * scale;
      return !std::isfinite(v) || (v != 0 && std::fabs(v) < 0x1p-1021);
    }
  }
  // out[i] = scaled(sums[i]) for i < n; true when some element may need the exact path.
  static bool round_pow2(const Slot* __restrict sums, T* __restrict out, std::size_t n, double scale) {
    if constexpr (std::is_same_v<T, float>) {
      for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<float>(sums[i] * scale);
      return false;  // only markers, which the caller looks for when the pool is not empty
    } else {
      unsigned bad = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const double v = (sums[i].lo == 0 ? sums[i].hi : sums[i].hi + sums[i].lo) * scale;
        out[i] = v;
        const bool special = !(std::fabs(v) <= std::numeric_limits<double>::max());
        const bool tiny = (v != 0) & (std::fabs(v) < 0x1p-1021);
        bad |= special | tiny;
      }
      return bad != 0;  // also genuine NaN and ±Inf: the caller's second look keeps them
    }
  }

  static T round_exact(const Slot& s, const Pool& pool, std::uint64_t n) {
    const double head = slot_head(s);
    if (is_marker(head)) return pool[marker_index(head)].round_div(n);
    if (!std::isfinite(head)) return static_cast<T>(head);  // NaN (payload unspecified), ±Inf
    ExactSum<T> e;
    if constexpr (std::is_same_v<T, float>) {
      e.add(s);
    } else {
      e.add(s.hi);
      e.add(s.lo);
    }
    if (e.is_zero()) return head == 0 ? static_cast<T>(head) : T(0);  // −0 only from a −0 slot
    return e.round_div(n);
  }
};

}  // namespace brickfmt::detail
