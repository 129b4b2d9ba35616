// Exact float means (spec/FORMAT.md §10.1, issue 12): every coarse voxel of a mean pyramid is
// the correctly rounded mean of the finite values of its level-0 footprint. Checked voxel by
// voxel against an exact-rational reference written independently of the library (GMP + MPFR,
// support/exact_mean_reference.hpp): the exact accumulator and its rounding on their own, then
// whole builds — the failure shapes, the spec's table, extremes, and random footprints.
//
// BRICKFMT_EXACT_MEAN_SCALE=N runs the property tests on N times as many footprints.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "builder/exact_float_sum.hpp"
#include "builder/float_mean.hpp"
#include "exact_mean_reference.hpp"
#include "inspect_exact_mean.hpp"  // brick-inspect --check-levels' own implementation
#include "memory_source.hpp"

namespace brickfmt {
namespace {

using testing::ReferenceMean;
using testing::ulp_distance;

std::uint64_t property_scale() {
  const char* s = std::getenv("BRICKFMT_EXACT_MEAN_SCALE");
  const long long v = s ? std::atoll(s) : 1;
  return v < 1 ? 1 : static_cast<std::uint64_t>(v);
}

template <class T>
bool same_result(T got, T want) {
  return (std::isnan(got) && std::isnan(want)) || std::memcmp(&got, &want, sizeof(T)) == 0;
}

// ---- random values ------------------------------------------------------------------------

// Values of T of every kind the spec names, from ordinary to extreme.
template <class T>
class ValueMaker {
 public:
  explicit ValueMaker(std::uint64_t seed) : rng_(seed) {}
  T normal(double sigma) { return static_cast<T>(std::normal_distribution<double>(0, sigma)(rng_)); }
  T any_magnitude() {  // a random significand at a random binary exponent, subnormals included
    const int lo = std::numeric_limits<T>::min_exponent - std::numeric_limits<T>::digits;
    const int e = std::uniform_int_distribution<int>(lo, std::numeric_limits<T>::max_exponent - 1)(rng_);
    const T v = static_cast<T>(std::ldexp(std::uniform_real_distribution<double>(1, 2)(rng_), e));
    return std::isfinite(v) ? (coin() ? v : -v) : std::numeric_limits<T>::max();
  }
  T subnormal() {
    const T m = std::numeric_limits<T>::denorm_min();
    const auto k = std::uniform_int_distribution<int>(1, 1 << 20)(rng_);
    const T v = m * static_cast<T>(k % (std::is_same_v<T, float> ? (1 << 23) : (1 << 20)));
    return coin() ? v : -v;
  }
  T huge() {
    const T big[] = {std::numeric_limits<T>::max(), static_cast<T>(1e30), std::ldexp(T(1), 100),
                     std::is_same_v<T, float> ? static_cast<T>(3e38) : static_cast<T>(1e300),
                     std::nextafter(std::numeric_limits<T>::max(), T(0))};
    return big[std::uniform_int_distribution<int>(0, 4)(rng_)];
  }
  // One of the kinds above, or ±0, a whole number, and (kinds = 7) NaN or ±Inf.
  T mixed(int kinds) {
    switch (pick(kinds)) {
      case 0:
        return any_magnitude();
      case 1:
        return subnormal();
      case 2:
        return coin() ? huge() : -huge();
      case 3:
        return normal(10);
      case 4:
        return T(coin() ? -0.0 : 0.0);
      case 5:
        return static_cast<T>(pick(4000) - 1024);
      default:
        return coin() ? std::numeric_limits<T>::quiet_NaN()
                      : (coin() ? std::numeric_limits<T>::infinity() : -std::numeric_limits<T>::infinity());
    }
  }
  bool coin(double p = 0.5) { return std::bernoulli_distribution(p)(rng_); }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  std::mt19937_64& rng() { return rng_; }

 private:
  std::mt19937_64 rng_;
};

// ---- 1. the exact accumulator -------------------------------------------------------------

template <class T>
class ExactFloatSumTyped : public ::testing::Test {};
using FloatTypes = ::testing::Types<float, double>;
TYPED_TEST_SUITE(ExactFloatSumTyped, FloatTypes);

// Sums of random values of every magnitude, divided by random counts, round like MPFR.
TYPED_TEST(ExactFloatSumTyped, RoundDivMatchesTheRationalReference) {
  using T = TypeParam;
  ValueMaker<T> make(11);
  const std::uint64_t cases = 60000 * property_scale();
  for (std::uint64_t c = 0; c < cases; ++c) {
    detail::ExactSum<T> sum;
    ReferenceMean<T> ref;
    const int n = 1 + make.pick(12);
    for (int i = 0; i < n; ++i) {
      const T v = make.mixed(6);
      sum.add(v);
      ref.add(v);
    }
    // Counts: small, powers of two, around 2^k ± 1, and up to the largest footprint (2^52).
    const std::uint64_t counts[] = {1,
                                    3,
                                    7,
                                    8,
                                    static_cast<std::uint64_t>(n) + make.pick(5),
                                    (std::uint64_t{1} << make.pick(53)) + make.pick(3),
                                    1 + (make.rng()() >> 12)};
    for (std::uint64_t count : counts) {
      if (count > (std::uint64_t{1} << 52)) count = std::uint64_t{1} << 52;
      if (sum.is_zero()) continue;  // zeros: the sign rule lives in the callers (tested below)
      const T got = sum.round_div(count), want = ref.mean_over(count);
      ASSERT_TRUE(same_result(got, want)) << "case " << c << " count " << count << ": got " << got << " want " << want;
    }
  }
}

// The largest sums a footprint can hold: 2^52 values of ±FLT_MAX / ±DBL_MAX, and the smallest.
TYPED_TEST(ExactFloatSumTyped, ExtremeFootprintsOf2To52Values) {
  using T = TypeParam;
  for (const T v : {std::numeric_limits<T>::max(), -std::numeric_limits<T>::max(), std::numeric_limits<T>::denorm_min(),
                    -std::numeric_limits<T>::denorm_min()}) {
    detail::ExactSum<T> sum;
    sum.add(v);
    for (int i = 0; i < 52; ++i) {
      detail::ExactSum<T> copy = sum;
      sum.add(copy);  // doubling: 2^52 copies of v
    }
    EXPECT_EQ(sum.round_div(std::uint64_t{1} << 52), v);
    // One value fewer than 2^52 in the count would put the mean above the range: not a footprint.
    EXPECT_EQ(sum.round_div((std::uint64_t{1} << 52) + 1),
              ReferenceMean<T>::round_rational(mpq_class(v) * mpq_class(mpz_class(1) << 52) /
                                               mpq_class(mpz_class((std::uint64_t{1} << 52) + 1))));
  }
}

// brick-inspect --check-levels computes the definition by its own means (tools/inspect):
// random footprints of every kind and size, specials and signed zeros included.
TYPED_TEST(ExactFloatSumTyped, CheckLevelsMeanMatchesTheRationalReference) {
  using T = TypeParam;
  ValueMaker<T> make(17);
  const std::uint64_t cases = 100000 * property_scale();
  for (std::uint64_t c = 0; c < cases; ++c) {
    brickinspect::FootprintMean<T> mean;
    ReferenceMean<T> ref;
    const int n = 1 + make.pick(make.coin(0.9) ? 8 : 200);
    const int kinds = make.coin(0.02) ? 7 : 6;  // now and then NaN and ±Inf
    for (int i = 0; i < n; ++i) {
      const T v = make.mixed(kinds);
      mean.add(v);
      ref.add(v);
    }
    const T got = mean.mean(static_cast<std::uint64_t>(n)), want = ref.mean();
    ASSERT_TRUE(same_result(got, want)) << "case " << c << " n " << n << ": got " << got << " want " << want;
  }
}

// ---- 2. the rounding of one fast sum by any count ------------------------------------------

template <class T>
using Rows = detail::FloatMeanRows<T>;

template <class T>
T reference_of_slot(const detail::FloatSlot<T>& s, std::uint64_t n) {
  if constexpr (std::is_same_v<T, float>) {  // a float32 slot is a double (a sum of floats)
    return ReferenceMean<float>::round_rational(mpq_class(s) / mpq_class(static_cast<unsigned long>(n)));
  } else {
    return ReferenceMean<double>::round_rational((mpq_class(s.hi) + mpq_class(s.lo)) /
                                                 mpq_class(static_cast<unsigned long>(n)));
  }
}

// Slots built to sit on, just above and just below the midpoints between adjacent results:
// the cases where a fast division would round twice. And random slots with random counts.
TYPED_TEST(ExactFloatSumTyped, RoundOneIsCorrectNearTiesAndEverywhere) {
  using T = TypeParam;
  using Slot = detail::FloatSlot<T>;
  ValueMaker<T> make(23);
  const detail::SumPool<T> no_pool;
  const std::uint64_t cases = 300000 * property_scale();
  std::uint64_t hard = 0;
  for (std::uint64_t c = 0; c < cases; ++c) {
    std::uint64_t n = 2 + make.pick(1000);
    if (make.coin(0.2)) n = 1 + (make.rng()() >> (12 + make.pick(40)));
    Slot s{};
    if (make.coin(0.5)) {
      // n × (the midpoint between r and its upper neighbour), nudged by a few units of 2^kLsb.
      const T r = make.coin(0.2) ? make.subnormal() : make.normal(std::ldexp(1.0, make.pick(200) - 100));
      const double ulp = static_cast<double>(std::nextafter(r, std::numeric_limits<T>::infinity())) - r;
      const double unit = std::is_same_v<T, float> ? 0x1p-149 : 0x1p-1074;
      if constexpr (std::is_same_v<T, float>) {
        if (n >= (1u << 28)) n = 3 + make.pick(100);  // keep r·n + the half ulp·n exact in a double
      }
      if (n % 2 == 1 && ulp < 2 * unit) ++n;  // keep midpoint·n a whole number of units
      const double half_n = (n % 2 == 0) ? ulp * static_cast<double>(n / 2) : (ulp / 2) * static_cast<double>(n);
      // A nudge of k units in the last place of the sum's last double (at least one unit).
      auto ulp_of = [unit](double v) {
        return std::max(unit, std::nextafter(std::fabs(v), std::numeric_limits<double>::infinity()) - std::fabs(v));
      };
      const int k = make.pick(5) - 2;
      if constexpr (std::is_same_v<T, float>) {
        s = static_cast<double>(r) * static_cast<double>(n) + half_n;  // exact: at most 25 + 28 bits
        s = s + k * ulp_of(s);                                         // exact, still a whole number of units
      } else {
        const double a = r * static_cast<double>(n);
        const double ae = std::fma(r, static_cast<double>(n), -a);  // exact
        const double tail = ae + half_n;
        const double nudge = k * ulp_of(tail), tail2 = tail + nudge;
        if (!std::isfinite(a) || detail::inexactness(tail, ae, half_n) != 0 ||
            detail::inexactness(tail2, tail, nudge) != 0)
          continue;
        s = Slot{a, tail2};
      }
      if (!std::isfinite(detail::slot_head(s))) continue;
      ++hard;
    } else {
      if constexpr (std::is_same_v<T, float>) {
        s = static_cast<double>(make.normal(1e6)) + static_cast<double>(make.normal(1e-3));
      } else {
        const double a = make.any_magnitude(), b = make.any_magnitude();
        const double h = a + b;
        if (!std::isfinite(h)) continue;
        const double bv = h - a, e = (a - (h - bv)) + (b - bv);
        s = Slot{h, e};
      }
    }
    const T got = Rows<T>::round_one(s, no_pool, n);
    const T want = reference_of_slot<T>(s, n);
    ASSERT_TRUE(same_result(got, want)) << "case " << c << " n " << n << ": got " << got << " want " << want;
  }
  EXPECT_GT(hard, cases / 4);
}

// ---- 3. whole builds ------------------------------------------------------------------------

template <class T>
VoxelType voxel_type_of() {
  return std::is_same_v<T, float> ? VoxelType::kF32 : VoxelType::kF64;
}

// What a check of a built file found.
struct LevelErrors {
  std::uint64_t voxels = 0, wrong = 0, max_ulps = 0;
  std::string first;
};

// Builds `values`, reads every level back and compares each coarse voxel with the reference
// over its level-0 footprint (footprint sums gathered level by level in exact arithmetic).
template <class T>
std::vector<LevelErrors> build_and_check(const Vec3u& dims, std::uint32_t comps, const Vec3d& spacing,
                                         const std::vector<T>& values, const Vec3u& brick) {
  VolumeDesc desc;
  desc.dims = dims;
  desc.type = voxel_type_of<T>();
  desc.components = comps;
  desc.spacing = spacing;
  testing::MemorySource source(desc, testing::to_bytes(values));
  testing::TempDir tmp;
  BuildOptions opt;
  opt.brick_inner = brick;
  opt.chain.codec = CodecSpec{CodecId::kLz4, 1};
  auto report = build_file(source, opt, tmp.file("m.brick"));
  EXPECT_TRUE(report) << report.status().message();
  std::vector<LevelErrors> out;
  if (!report) return out;
  auto reader = Reader::open(tmp.file("m.brick"));
  EXPECT_TRUE(reader) << reader.status().message();
  if (!reader) return out;
  out.resize(reader->level_count());
  std::vector<ReferenceMean<T>> sums(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) sums[i].add(values[i]);
  Vec3u fine_dims = dims, fine_f{1, 1, 1};
  for (std::size_t k = 1; k < reader->level_count(); ++k) {
    const LevelGeometry& lv = reader->level(k);
    std::vector<ReferenceMean<T>> next(product(lv.dims) * comps);
    for (std::uint64_t z = 0; z < fine_dims[2]; ++z)
      for (std::uint64_t y = 0; y < fine_dims[1]; ++y)
        for (std::uint64_t x = 0; x < fine_dims[0]; ++x) {
          // The coarse voxel whose level-0 footprint holds this voxel's footprint.
          const std::uint64_t cx = x * fine_f[0] / lv.factors[0], cy = y * fine_f[1] / lv.factors[1],
                              cz = z * fine_f[2] / lv.factors[2];
          for (std::uint32_t c = 0; c < comps; ++c)
            next[((cz * lv.dims[1] + cy) * lv.dims[0] + cx) * comps + c].add(
                sums[((z * fine_dims[1] + y) * fine_dims[0] + x) * comps + c]);
        }
    sums = std::move(next);
    fine_dims = lv.dims;
    fine_f = lv.factors;
    std::vector<std::byte> got(product(lv.dims) * comps * sizeof(T));
    EXPECT_TRUE(reader->read_box(k, Box{{0, 0, 0}, lv.dims}, got).is_ok());
    const auto g = testing::from_bytes<T>(got);
    LevelErrors& e = out[k];
    for (std::size_t i = 0; i < g.size(); ++i) {
      // The footprint's count from the geometry, independently of the reference's own count.
      const std::uint64_t v = i / comps, x = v % lv.dims[0], y = v / lv.dims[0] % lv.dims[1],
                          z = v / lv.dims[0] / lv.dims[1];
      const std::uint64_t count = footprint_extent(x, lv.factors[0], dims[0]) *
                                  footprint_extent(y, lv.factors[1], dims[1]) *
                                  footprint_extent(z, lv.factors[2], dims[2]);
      EXPECT_EQ(sums[i].count(), count);
      const T want = sums[i].mean();
      ++e.voxels;
      if (same_result(g[i], want)) continue;
      if (e.wrong++ == 0) {
        e.first = "level " + std::to_string(k) + " voxel (" + std::to_string(x) + "," + std::to_string(y) + "," +
                  std::to_string(z) + ") c" + std::to_string(i % comps) + ": got " + std::to_string(g[i]) + " want " +
                  std::to_string(want);
      }
      e.max_ulps = std::max(e.max_ulps, ulp_distance(g[i], want));
    }
  }
  return out;
}

template <class T>
void expect_exact(const std::vector<LevelErrors>& levels, std::size_t min_levels) {
  EXPECT_GE(levels.size(), min_levels);
  std::uint64_t total = 0;
  for (std::size_t k = 1; k < levels.size(); ++k) {
    EXPECT_EQ(levels[k].wrong, 0u) << levels[k].wrong << " of " << levels[k].voxels << " voxels wrong (max "
                                   << levels[k].max_ulps << " ulp); first: " << levels[k].first;
    total += levels[k].voxels;
  }
  EXPECT_GT(total, 0u);
}

// Issue 12: float32 2×2×2 footprints holding a large ± pair (±FLT_MAX, ±1e30, ±2^100) beside
// N(0, 10) values and, now and then, a subnormal. Before: almost every voxel wrong, e.g. 0.0
// stored where the mean is −0.8447.
TEST(ExactMeanBuild, Float32CancellingPairsBesideNoise) {
  const Vec3u dims{64, 62, 33};  // odd z: clipped footprints at the top
  ValueMaker<float> make(7);
  std::vector<float> v(product(dims));
  for (auto& x : v) x = make.normal(10);
  const float big[] = {std::numeric_limits<float>::max(), 1e30f, std::ldexp(1.0f, 100)};
  for (std::uint64_t z = 0; z + 1 < dims[2]; z += 2)
    for (std::uint64_t y = 0; y < dims[1]; y += 2)
      for (std::uint64_t x = 0; x < dims[0]; x += 2) {
        auto at = [&](int i) -> float& {
          return v[((z + (i >> 2)) * dims[1] + y + ((i >> 1) & 1)) * dims[0] + x + (i & 1)];
        };
        const int a = make.pick(8), b = (a + 1 + make.pick(7)) % 8;
        const float L = big[make.pick(3)];
        at(a) = L;
        at(b) = -L;
        if (make.coin(0.1)) at((b + 1) % 8 == a ? (b + 2) % 8 : (b + 1) % 8) = make.subnormal();
      }
  expect_exact<float>(build_and_check<float>(dims, 1, {1, 1, 1}, v, {8, 8, 8}), 4);
}

// Issue 12: float64 N(0, 1e300) with 4×4×4 blocks of ±DBL_MAX; checked at every level, level 3
// (footprints of 512) included. Before: a level-3 voxel 2.2·10^6 ulp off.
TEST(ExactMeanBuild, Float64HugeNoiseWithDblMaxBlocks) {
  const Vec3u dims{48, 40, 32};
  ValueMaker<double> make(9);
  std::vector<double> v(product(dims));
  for (auto& x : v) x = make.normal(1e300);
  for (std::uint64_t z = 0; z < dims[2]; z += 4)
    for (std::uint64_t y = 0; y < dims[1]; y += 4)
      for (std::uint64_t x = 0; x < dims[0]; x += 4) {
        if (!make.coin(0.3)) continue;
        const double s = make.coin() ? std::numeric_limits<double>::max() : -std::numeric_limits<double>::max();
        for (std::uint64_t i = 0; i < 64; ++i) v[((z + i / 16) * dims[1] + y + i / 4 % 4) * dims[0] + x + i % 4] = s;
      }
  const auto levels = build_and_check<double>(dims, 1, {1, 1, 1}, v, {8, 8, 8});
  ASSERT_GE(levels.size(), 4u);
  EXPECT_GT(levels[3].voxels, 0u);
  expect_exact<double>(levels, 4);
}

// The one voxel of level 1 of a 2×2×2 volume of `children` (x fastest) under `filter`.
template <class T>
T coarse_voxel(const std::vector<T>& children, DownsampleFilter filter) {
  VolumeDesc desc;
  desc.dims = {2, 2, 2};
  desc.type = voxel_type_of<T>();
  testing::MemorySource source(desc, testing::to_bytes(children));
  testing::TempDir tmp;
  BuildOptions opt;
  opt.brick_inner = {1, 1, 1};
  opt.downsample = filter;
  T got{};
  auto report = build_file(source, opt, tmp.file("t.brick"));
  EXPECT_TRUE(report) << report.status().message();
  auto reader = Reader::open(tmp.file("t.brick"));
  EXPECT_TRUE(reader);
  if (!report || !reader) return got;
  EXPECT_EQ(reader->level_count(), 2u);
  EXPECT_TRUE(reader->read_box(1, Box{{0, 0, 0}, {1, 1, 1}}, std::as_writable_bytes(std::span(&got, 1))).is_ok());
  return got;
}

// The mean column of spec §10.3, and the rows added with exact means (all their columns).
TEST(ExactMeanBuild, SpecTableRows) {
  const float kNan = std::numeric_limits<float>::quiet_NaN(), kInf = std::numeric_limits<float>::infinity();
  const float M = std::numeric_limits<float>::max(), d = std::numeric_limits<float>::denorm_min();
  struct Row {
    std::vector<float> children;
    float mean;
  };
  const Row rows[] = {
      {{kNan, 1, 2, 3, 4, 5, 6, 7}, kNan},
      {{kInf, 1, 1, 1, 1, 1, 1, 1}, kInf},
      {{-kInf, kInf, 0, 0, 0, 0, 0, 0}, kNan},
      {{M, M, M, M, M, M, M, M}, M},
      {{M, M, M, M, 0, 0, 0, 0}, M / 2},
      {{d, d, d, d, d, d, d, d}, d},
      {{d, d, d, d, 0, 0, 0, 0}, 0.0f},  // 2^-150: a tie, to even
      {{d, d, d, d, d, 0, 0, 0}, d},
      {{-0.0f, -0.0f, -0.0f, -0.0f, -0.0f, -0.0f, -0.0f, -0.0f}, -0.0f},
      {{0.0f, -0.0f, -0.0f, -0.0f, -0.0f, -0.0f, -0.0f, -0.0f}, 0.0f},
      {{M, -M, 1, 2, 3, 4, 5, 6}, 2.625f},                             // cancellation: exactly 21/8
      {{M, 1, -M, 2, 3, 4, 5, -6}, 1.125f},                            // the pair apart, in child order
      {{1e30f, -1e30f, d, 0, 0, 0, 0, 0}, 0.0f},                       // 2^-149/8 rounds to +0
      {{1e30f, -1e30f, -d, 0, 0, 0, 0, 0}, -0.0f},                     // … and keeps its sign
      {{M, M, M, M, M, M, M, -M}, std::bit_cast<float>(0x7f3fffffu)},  // 6·FLT_MAX/8 = 0x1.7ffffep+127
      {{1, 1, 1, 1, 1, 1, 1, std::nextafter(1.0f, 2.0f)}, 1.0f},       // 1 + 2^-26: rounds to 1
      {{-d, 0, 0, 0, 0, 0, 0, 0}, -0.0f},
  };
  for (const Row& r : rows) {
    const float got = coarse_voxel(r.children, DownsampleFilter::kMean);
    ReferenceMean<float> ref;
    for (float c : r.children) ref.add(c);
    EXPECT_TRUE(same_result(got, r.mean)) << "children[0] " << r.children[0] << ": got " << got << " want " << r.mean;
    EXPECT_TRUE(same_result(ref.mean(), r.mean)) << "the reference disagrees with the table";
  }
  // The other columns (median, min, max, mode, nearest) of the rows the exact mean added.
  struct Others {
    std::vector<float> children;
    float median, min, max, mode, nearest;
  };
  const Others others[] = {
      {{M, -M, 1, 2, 3, 4, 5, 6}, 3, -M, M, -M, M},
      {{M, M, M, M, M, M, M, -M}, M, -M, M, M, M},
      {{1e30f, -1e30f, d, 0, 0, 0, 0, 0}, 0, -1e30f, 1e30f, 0, 1e30f},
      {{1e30f, -1e30f, -d, 0, 0, 0, 0, 0}, 0, -1e30f, 1e30f, 0, 1e30f},
  };
  for (const Others& o : others) {
    EXPECT_EQ(coarse_voxel(o.children, DownsampleFilter::kMedian), o.median);
    EXPECT_EQ(coarse_voxel(o.children, DownsampleFilter::kMin), o.min);
    EXPECT_EQ(coarse_voxel(o.children, DownsampleFilter::kMax), o.max);
    EXPECT_EQ(coarse_voxel(o.children, DownsampleFilter::kMode), o.mode);
    EXPECT_EQ(coarse_voxel(o.children, DownsampleFilter::kNearest), o.nearest);
  }
  // float64: DBL_MAX, DBL_MAX, −DBL_MAX, 2^-1074, 4 × 0: mean DBL_MAX / 8, median and mode 0.
  const double D = std::numeric_limits<double>::max();
  const std::vector<double> f64{D, D, -D, std::numeric_limits<double>::denorm_min(), 0, 0, 0, 0};
  EXPECT_EQ(coarse_voxel(f64, DownsampleFilter::kMean), D / 8);
  EXPECT_EQ(coarse_voxel(f64, DownsampleFilter::kMedian), 0.0);
  EXPECT_EQ(coarse_voxel(f64, DownsampleFilter::kMin), -D);
  EXPECT_EQ(coarse_voxel(f64, DownsampleFilter::kMax), D);
  EXPECT_EQ(coarse_voxel(f64, DownsampleFilter::kMode), 0.0);
  EXPECT_EQ(coarse_voxel(f64, DownsampleFilter::kNearest), D);
}

// Whole volumes of one extreme value, and alternating extremes, down to a one-voxel level.
TEST(ExactMeanBuild, ExtremeVolumesThroughEveryLevel) {
  const Vec3u dims{33, 17, 9};
  for (int kind = 0; kind < 4; ++kind) {
    std::vector<double> v(product(dims));
    for (std::size_t i = 0; i < v.size(); ++i) {
      const double M = std::numeric_limits<double>::max(), d = std::numeric_limits<double>::denorm_min();
      v[i] = kind == 0 ? M : kind == 1 ? (i % 2 ? M : -M) : kind == 2 ? (i % 3 ? d : -d) : (i % 5 ? M : d);
    }
    expect_exact<double>(build_and_check<double>(dims, 1, {1, 1, 1}, v, {4, 4, 4}), 4);
    std::vector<float> f(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      const float M = std::numeric_limits<float>::max(), d = std::numeric_limits<float>::denorm_min();
      f[i] = kind == 0 ? M : kind == 1 ? (i % 2 ? M : -M) : kind == 2 ? (i % 3 ? d : -d) : (i % 5 ? M : d);
    }
    expect_exact<float>(build_and_check<float>(dims, 1, {1, 1, 1}, f, {4, 4, 4}), 4);
  }
}

// Random footprints: each 2×2×2 block of level 0 follows one recipe (ordinary noise at any
// scale, cancelling pairs, lone huge values, subnormals, any magnitude, integers, exact ties,
// specials, signed zeros, whole blocks of ±MAX that cancel a level up), in odd-sized, clipped,
// anisotropic and two-component volumes.
template <class T>
std::vector<T> random_footprints(const Vec3u& dims, std::uint32_t comps, std::uint64_t seed) {
  ValueMaker<T> make(seed);
  std::vector<T> v(product(dims) * comps);
  const T M = std::numeric_limits<T>::max();
  for (std::uint64_t bz = 0; bz < dims[2]; bz += 2)
    for (std::uint64_t by = 0; by < dims[1]; by += 2)
      for (std::uint64_t bx = 0; bx < dims[0]; bx += 2)
        for (std::uint32_t c = 0; c < comps; ++c) {
          const int recipe = make.pick(12);
          const double sigma = std::ldexp(
              1.0, make.pick(std::is_same_v<T, float> ? 200 : 1800) - (std::is_same_v<T, float> ? 100 : 900));
          const T r = make.normal(100);
          const T big = make.huge();
          const T block_sign = make.coin() ? M : -M;
          int i = 0;
          for (std::uint64_t z = bz; z < std::min(bz + 2, dims[2]); ++z)
            for (std::uint64_t y = by; y < std::min(by + 2, dims[1]); ++y)
              for (std::uint64_t x = bx; x < std::min(bx + 2, dims[0]); ++x, ++i) {
                T val = make.normal(sigma);
                switch (recipe) {
                  case 0:
                    val = make.normal(10);
                    break;
                  case 1:  // a cancelling pair at children 1 and 6 (or wherever the clip leaves them)
                    val = i == 1 ? big : i == 6 ? -big : (make.coin(0.1) ? make.subnormal() : make.normal(10));
                    break;
                  case 2:
                    val = i == 0 ? big : make.normal(10);
                    break;
                  case 3:
                    val = make.coin(0.3) ? T(make.coin() ? 0.0 : -0.0) : make.subnormal();
                    break;
                  case 4:
                    val = make.any_magnitude();
                    break;
                  case 5:
                    val = static_cast<T>(make.pick(4000) - 1024);
                    break;
                  case 6:  // r and its neighbour: the mean is often a midpoint (ties to even)
                    val = i % 2 ? r : std::nextafter(r, std::numeric_limits<T>::infinity());
                    break;
                  case 7: {
                    const int s = make.pick(20);
                    val = s == 0   ? std::numeric_limits<T>::quiet_NaN()
                          : s == 1 ? std::numeric_limits<T>::infinity()
                          : s == 2 ? -std::numeric_limits<T>::infinity()
                                   : make.normal(sigma);
                    break;
                  }
                  case 8:
                    val = T(make.coin(0.9) ? -0.0 : 0.0);
                    break;
                  case 9:  // a whole block of ±MAX: neighbouring blocks cancel a level up
                    val = block_sign;
                    break;
                  case 10:
                    val = make.coin(0.5) ? big : -big;
                    break;
                  default:
                    break;
                }
                v[((z * dims[1] + y) * dims[0] + x) * comps + c] = val;
              }
        }
  return v;
}

TEST(ExactMeanProperty, RandomFootprintsFloat32) {
  const std::uint64_t s = property_scale();
  const Vec3u iso{255, 253, 33 * s};
  expect_exact<float>(build_and_check<float>(iso, 1, {1, 1, 1}, random_footprints<float>(iso, 1, 31), {32, 32, 16}), 4);
  const Vec3u aniso{127, 125, 24 * s};  // z at 3× the spacing: halved later than x and y
  expect_exact<float>(build_and_check<float>(aniso, 2, {1, 1, 3}, random_footprints<float>(aniso, 2, 37), {16, 16, 16}),
                      4);
}

TEST(ExactMeanProperty, RandomFootprintsFloat64) {
  const std::uint64_t s = property_scale();
  const Vec3u iso{129, 127, 31 * s};
  expect_exact<double>(build_and_check<double>(iso, 1, {1, 1, 1}, random_footprints<double>(iso, 1, 41), {16, 16, 16}),
                       4);
  const Vec3u aniso{65, 63, 20 * s};
  expect_exact<double>(build_and_check<double>(aniso, 3, {3, 1, 1}, random_footprints<double>(aniso, 3, 43), {8, 8, 8}),
                       4);
}

// ---- 4. the row kernel: every shape the vectorised fast path takes ---------------------------

// One accumulated output row and, per output slot, the reference over the level-0 values
// that went into it.
template <class T>
struct RowResult {
  std::vector<detail::FloatSlot<T>> slots;
  detail::SumPool<T> pool;
  std::vector<ReferenceMean<T>> refs;
};

// A row of level-0 values: ordinary noise (the fast path), or now and then a value of any kind
// (cancelling huge values, subnormals, specials, signed zeros: the slow path), per `wild`.
template <class T>
std::vector<T> kernel_row(ValueMaker<T>& make, std::size_t n, double wild) {
  std::vector<T> r(n);
  for (T& v : r) v = make.coin(wild) ? make.mixed(7) : make.normal(10);
  return r;
}

// Accumulates `planes` planes of (one or two) input rows into one output row, as the cascade
// does: the first plane sets, the others add. Inputs are level-0 values (`fine` empty) or the
// slots of finer rows (`fine`: one RowResult per input row and plane), whose references add up.
template <class T>
RowResult<T> accumulate_planes(ValueMaker<T>& make, const std::vector<RowResult<T>>& fine, std::uint64_t nx,
                               std::uint32_t comps, bool hx, bool two_rows, int planes, double wild) {
  using Slot = detail::FloatSlot<T>;
  const std::uint64_t mx = hx ? (nx + 1) / 2 : nx;
  RowResult<T> res;
  res.slots.assign(mx * comps, Slot{});
  res.refs.assign(mx * comps, ReferenceMean<T>{});
  std::vector<double> err(mx * comps);
  const int rows = two_rows ? 2 : 1;
  for (int p = 0; p < planes; ++p) {
    std::vector<T> values[2];
    std::vector<const ReferenceMean<T>*> in_refs[2];
    for (int r = 0; r < rows; ++r) {
      if (fine.empty()) values[r] = kernel_row(make, nx * comps, wild);
      for (std::uint64_t i = 0; i < nx * comps; ++i)
        in_refs[r].push_back(fine.empty() ? nullptr : &fine[p * rows + r].refs[i]);
    }
    const int r1 = two_rows ? 1 : 0;
    if (fine.empty()) {
      const detail::MeanRowInput<T, T> a{values[0].data(), nullptr}, b{values[r1].data(), nullptr};
      Rows<T>::accumulate(a, b, two_rows, nx, mx, hx, comps, res.slots.data(), res.pool, p == 0, err.data());
    } else {
      const RowResult<T>& f0 = fine[p * rows];
      const RowResult<T>& f1 = fine[p * rows + r1];
      const detail::MeanRowInput<Slot, T> a{f0.slots.data(), &f0.pool}, b{f1.slots.data(), &f1.pool};
      Rows<T>::accumulate(a, b, two_rows, nx, mx, hx, comps, res.slots.data(), res.pool, p == 0, err.data());
    }
    EXPECT_LE(res.pool.size(), mx * comps);
    for (int r = 0; r < rows; ++r)
      for (std::uint64_t x = 0; x < nx; ++x)
        for (std::uint32_t c = 0; c < comps; ++c) {
          ReferenceMean<T>& ref = res.refs[(hx ? x / 2 : x) * comps + c];
          if (fine.empty())
            ref.add(values[r][x * comps + c]);
          else
            ref.add(*in_refs[r][x * comps + c]);
        }
  }
  return res;
}

template <class T>
void expect_row_means(const RowResult<T>& res, const std::string& what) {
  for (std::size_t i = 0; i < res.slots.size(); ++i) {
    const T got = Rows<T>::round_one(res.slots[i], res.pool, res.refs[i].count());
    const T want = res.refs[i].mean();
    ASSERT_TRUE(same_result(got, want)) << what << " slot " << i << " count " << res.refs[i].count() << ": got " << got
                                        << " want " << want;
  }
}

// Components 1–4 (the vectorised kernels) and 5 (the general loop); x halved or not; one or
// two child rows; odd, even, one-voxel and one-pair rows; one to three planes; level-0 values
// and, a level up, the slots (and pools) of finer rows; ordinary rows and rows with extremes.
TYPED_TEST(ExactFloatSumTyped, RowKernelOfEveryShapeMatchesTheReference) {
  using T = TypeParam;
  ValueMaker<T> make(29);
  std::uint64_t shapes = 0;
  for (std::uint32_t comps = 1; comps <= 5; ++comps)
    for (const bool hx : {true, false})
      for (const bool two_rows : {true, false})
        for (const std::uint64_t nx : {1, 2, 3, 8, 37})
          for (const int planes : {1, 2, 3})
            for (const double wild : {0.0, 0.05, 0.5}) {
              const std::string what = "comps " + std::to_string(comps) + " hx " + std::to_string(hx) + " rows " +
                                       std::to_string(two_rows ? 2 : 1) + " nx " + std::to_string(nx) + " planes " +
                                       std::to_string(planes) + " wild " + std::to_string(wild);
              // Level 0 → 1, and each of the planes × rows inputs of level 1 → 2 from its own rows.
              std::vector<RowResult<T>> fine;
              const std::uint64_t nx0 = hx ? 2 * nx - (nx % 2) : nx;  // level-0 row giving nx slots
              for (int i = 0; i < planes * (two_rows ? 2 : 1); ++i) {
                fine.push_back(accumulate_planes<T>(make, {}, nx0, comps, hx, two_rows, planes, wild));
                expect_row_means(fine.back(), what + " (level 0)");
              }
              expect_row_means(accumulate_planes<T>(make, fine, nx, comps, hx, two_rows, planes, wild), what);
              ++shapes;
            }
  EXPECT_EQ(shapes, 5u * 2 * 2 * 5 * 3 * 3);
}

// The property test over millions of footprints: rows of random shape (components 1–4, x
// halved or not, one or two child rows, any length, one or two planes) and random content
// (from pure noise to every value extreme), each footprint's mean against the reference.
// About 2 million footprints (a few seconds); BRICKFMT_EXACT_MEAN_SCALE=N for N times as many.
TYPED_TEST(ExactFloatSumTyped, MillionsOfRandomFootprintsThroughTheRowKernel) {
  using T = TypeParam;
  ValueMaker<T> make(31);
  const std::uint64_t want = 1000000 * property_scale();  // per type: 2 million for both
  std::uint64_t footprints = 0, rows = 0;
  const double wilds[] = {0.0, 0.01, 0.1, 0.5, 1.0};
  while (footprints < want) {
    const std::uint32_t comps = 1 + make.pick(4);
    const bool hx = make.coin(0.8), two_rows = make.coin(0.8);
    const std::uint64_t nx = 1 + make.pick(make.coin(0.9) ? 256 : 8);
    const int planes = make.coin(0.8) ? 2 : 1;
    const RowResult<T> res = accumulate_planes<T>(make, {}, nx, comps, hx, two_rows, planes, wilds[make.pick(5)]);
    expect_row_means(res, "row " + std::to_string(rows));
    if (::testing::Test::HasFatalFailure()) return;
    footprints += res.slots.size();
    ++rows;
  }
  ::testing::Test::RecordProperty("footprints", std::to_string(footprints));
}

// ---- 5. memory: the exact pool stays inside the estimate's worst case ------------------------

// Every footprint of a row needs the exact accumulator: the row's pool holds at most one
// entry per slot, in the one reservation build_plan.cpp counts.
TEST(ExactMeanRows, PoolStaysWithinOneEntryPerSlot) {
  const std::uint64_t nx = 64, mx = 32;
  std::vector<float> row0(nx), row1(nx);
  for (std::uint64_t i = 0; i < nx; ++i) {
    row0[i] = i % 2 ? std::numeric_limits<float>::max() : std::numeric_limits<float>::denorm_min();
    row1[i] = 1e-30f;
  }
  std::vector<double> out(mx);
  detail::SumPool<float> pool;
  std::vector<double> err(mx);  // one component
  const detail::MeanRowInput<float, float> a{row0.data(), nullptr}, b{row1.data(), nullptr};
  for (int plane = 0; plane < 2; ++plane) {
    Rows<float>::accumulate(a, b, true, nx, mx, true, 1, out.data(), pool, plane == 0, err.data());
    EXPECT_LE(pool.size(), mx);
    EXPECT_EQ(pool.capacity(), mx);
  }
  for (double s : out) EXPECT_TRUE(detail::is_marker(s));
  for (std::uint64_t x = 0; x < mx; ++x) {
    ReferenceMean<float> ref;
    for (int p = 0; p < 2; ++p)
      for (float v : {row0[2 * x], row0[2 * x + 1], row1[2 * x], row1[2 * x + 1]}) ref.add(v);
    EXPECT_EQ(Rows<float>::round_one(out[x], pool, 8), ref.mean());
  }
}

}  // namespace
}  // namespace brickfmt
