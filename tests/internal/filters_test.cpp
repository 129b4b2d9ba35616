// The downsampling filters: their definitions on specials (NaN, ±Inf, ±0,
// subnormals, type limits), and whole builds against independent references.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "builder/downsample_filters.hpp"
#include "memory_source.hpp"

namespace brickfmt {
namespace {

using detail::reduce_children;
constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(Filters, NanIsIgnoredUnlessAllChildrenAreNan) {
  const float v[4] = {kNan, 3.0f, kNan, 1.0f};
  EXPECT_EQ(reduce_children(DownsampleFilter::kMin, v, 4), 1.0f);
  EXPECT_EQ(reduce_children(DownsampleFilter::kMax, v, 4), 3.0f);
  EXPECT_EQ(reduce_children(DownsampleFilter::kMedian, v, 4), 1.0f);           // lower median of {1, 3}
  EXPECT_EQ(reduce_children(DownsampleFilter::kMode, v, 4), 1.0f);             // tie → smallest
  EXPECT_TRUE(std::isnan(reduce_children(DownsampleFilter::kNearest, v, 4)));  // first child, whatever it is
  const float all_nan[2] = {kNan, kNan};
  for (auto f : {DownsampleFilter::kMin, DownsampleFilter::kMax, DownsampleFilter::kMedian, DownsampleFilter::kMode}) {
    EXPECT_TRUE(std::isnan(reduce_children(f, all_nan, 2)));
  }
}

TEST(Filters, InfinitiesAndSignedZeros) {
  const float v[4] = {kInf, -kInf, 0.0f, -0.0f};
  EXPECT_EQ(reduce_children(DownsampleFilter::kMin, v, 4), -kInf);
  EXPECT_EQ(reduce_children(DownsampleFilter::kMax, v, 4), kInf);
  // sorted by order key: -inf, -0, +0, +inf → lower median is -0
  const float m = reduce_children(DownsampleFilter::kMedian, v, 4);
  EXPECT_TRUE(m == 0.0f && std::signbit(m));
  const float z[2] = {0.0f, -0.0f};
  EXPECT_TRUE(std::signbit(reduce_children(DownsampleFilter::kMin, z, 2)));  // -0 < +0 by key
  EXPECT_FALSE(std::signbit(reduce_children(DownsampleFilter::kMax, z, 2)));
  const float sub[3] = {std::numeric_limits<float>::denorm_min(), 0.0f, std::numeric_limits<float>::denorm_min()};
  EXPECT_EQ(reduce_children(DownsampleFilter::kMode, sub, 3), std::numeric_limits<float>::denorm_min());
  EXPECT_EQ(reduce_children(DownsampleFilter::kMax, sub, 3), std::numeric_limits<float>::denorm_min());
}

TEST(Filters, IntegerLimits) {
  const std::int64_t v[3] = {std::numeric_limits<std::int64_t>::min(), 5, std::numeric_limits<std::int64_t>::max()};
  EXPECT_EQ(reduce_children(DownsampleFilter::kMin, v, 3), std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(reduce_children(DownsampleFilter::kMax, v, 3), std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(reduce_children(DownsampleFilter::kMedian, v, 3), 5);
  const std::uint64_t u[4] = {7, std::numeric_limits<std::uint64_t>::max(), 7,
                              std::numeric_limits<std::uint64_t>::max()};
  EXPECT_EQ(reduce_children(DownsampleFilter::kMode, u, 4), 7u);  // tie → smallest
  EXPECT_EQ(reduce_children(DownsampleFilter::kMedian, u, 4), 7u);
}

TEST(Filters, ModeOfLabels) {
  const std::uint8_t v[8] = {3, 3, 9, 9, 9, 1, 1, 3};
  EXPECT_EQ(reduce_children(DownsampleFilter::kMode, v, 8), 3);  // 3 and 9 three times each → smallest
  const std::uint8_t w[8] = {3, 9, 9, 9, 9, 1, 1, 3};
  EXPECT_EQ(reduce_children(DownsampleFilter::kMode, w, 8), 9);
}

// A whole build with min / max / nearest equals the footprint definition over level 0.
template <class T>
std::vector<T> reference_level(const std::vector<T>& l0, const Vec3u& n0, const LevelGeometry& lv, DownsampleFilter f) {
  std::vector<T> out(product(lv.dims));
  for (std::uint64_t z = 0; z < lv.dims[2]; ++z)
    for (std::uint64_t y = 0; y < lv.dims[1]; ++y)
      for (std::uint64_t x = 0; x < lv.dims[0]; ++x) {
        T best{};
        bool have = false;
        for (std::uint64_t zz = z * lv.factors[2]; zz < std::min((z + 1) * lv.factors[2], n0[2]); ++zz)
          for (std::uint64_t yy = y * lv.factors[1]; yy < std::min((y + 1) * lv.factors[1], n0[1]); ++yy)
            for (std::uint64_t xx = x * lv.factors[0]; xx < std::min((x + 1) * lv.factors[0], n0[0]); ++xx) {
              const T v = l0[(zz * n0[1] + yy) * n0[0] + xx];
              if (!have || (f == DownsampleFilter::kMin && v < best) || (f == DownsampleFilter::kMax && v > best))
                best = v;
              have = true;
            }
        if (f == DownsampleFilter::kNearest)
          best = l0[((z * lv.factors[2]) * n0[1] + y * lv.factors[1]) * n0[0] + x * lv.factors[0]];
        out[(z * lv.dims[1] + y) * lv.dims[0] + x] = best;
      }
  return out;
}

TEST(Filters, WholeBuildMatchesFootprintDefinition) {
  const Vec3u dims{23, 19, 17};
  std::mt19937 rng(5);
  std::vector<std::int16_t> v(product(dims));
  for (auto& x : v) x = static_cast<std::int16_t>(rng());
  VolumeDesc desc;
  desc.dims = dims;
  desc.type = VoxelType::kI16;
  for (auto f : {DownsampleFilter::kMin, DownsampleFilter::kMax, DownsampleFilter::kNearest, DownsampleFilter::kMedian,
                 DownsampleFilter::kMode}) {
    testing::MemorySource src(desc, testing::to_bytes(v));
    testing::TempDir tmp;
    BuildOptions opt;
    opt.downsample = f;
    opt.brick_inner = {4, 4, 4};
    ASSERT_TRUE(build_file(src, opt, tmp.file("f.brick")));
    auto r = Reader::open(tmp.file("f.brick"));
    ASSERT_TRUE(r);
    EXPECT_EQ(r->description().downsample, f);
    std::vector<std::int16_t> prev = v;
    for (std::size_t k = 1; k < r->level_count(); ++k) {
      const auto& lv = r->level(k);
      std::vector<std::byte> got(product(lv.dims) * 2);
      ASSERT_TRUE(r->read_box(k, Box{{0, 0, 0}, lv.dims}, got).is_ok());
      const auto g = testing::from_bytes<std::int16_t>(got);
      if (f == DownsampleFilter::kMedian || f == DownsampleFilter::kMode) {
        // Defined on the 2x2x2 children in the previous level.
        const auto& pl = r->level(k - 1);
        for (std::uint64_t z = 0; z < lv.dims[2]; ++z)
          for (std::uint64_t y = 0; y < lv.dims[1]; ++y)
            for (std::uint64_t x = 0; x < lv.dims[0]; ++x) {
              std::vector<std::int16_t> ch;
              for (std::uint64_t zz = 2 * z; zz < std::min(2 * z + 2, pl.dims[2]); ++zz)
                for (std::uint64_t yy = 2 * y; yy < std::min(2 * y + 2, pl.dims[1]); ++yy)
                  for (std::uint64_t xx = 2 * x; xx < std::min(2 * x + 2, pl.dims[0]); ++xx)
                    ch.push_back(prev[(zz * pl.dims[1] + yy) * pl.dims[0] + xx]);
              std::sort(ch.begin(), ch.end());
              const int n = static_cast<int>(ch.size());
              std::int16_t want = ch[(n - 1) / 2];
              if (f == DownsampleFilter::kMode) {
                int best = 0;
                for (int i = 0; i < n;) {
                  int j = i;
                  while (j < n && ch[j] == ch[i]) ++j;
                  if (j - i > best) {
                    best = j - i;
                    want = ch[i];
                  }
                  i = j;
                }
              }
              ASSERT_EQ(g[(z * lv.dims[1] + y) * lv.dims[0] + x], want) << downsample_filter_name(f) << " level " << k;
            }
      } else {
        ASSERT_EQ(g, reference_level(v, dims, lv, f)) << downsample_filter_name(f) << " level " << k;
      }
      prev = g;
    }
  }
}

}  // namespace
}  // namespace brickfmt
