// brick-bench's arithmetic: the ghost overhead formula and its measured
// counterpart, data error, budgets and the recommendation's choice.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "bench_metrics.hpp"
#include "bench_sweep.hpp"
#include "brickfmt/geometry.hpp"

namespace brickbench {
namespace {

TEST(BenchGhostOverhead, FormulaIsTheCubicRatio) {
  EXPECT_DOUBLE_EQ(ghost_overhead_formula({32, 32, 32}, 0), 1.0);
  EXPECT_DOUBLE_EQ(ghost_overhead_formula({32, 32, 32}, 1), std::pow(34.0 / 32.0, 3));
  EXPECT_DOUBLE_EQ(ghost_overhead_formula({16, 16, 16}, 2), std::pow(20.0 / 16.0, 3));
  EXPECT_DOUBLE_EQ(ghost_overhead_formula({64, 32, 16}, 1), (66.0 / 64) * (34.0 / 32) * (18.0 / 16));
}

TEST(BenchGhostOverhead, MeasuredEqualsFormulaWhenBricksTileTheLevel) {
  brickfmt::LevelGeometry level;
  level.dims = {64, 64, 64};
  level.brick_grid = brickfmt::brick_grid_for(level.dims, {32, 32, 32});
  const std::vector<brickfmt::LevelGeometry> levels{level};
  EXPECT_NEAR(ghost_overhead_measured(levels, {32, 32, 32}, 1), ghost_overhead_formula({32, 32, 32}, 1), 1e-12);
}

TEST(BenchGhostOverhead, EdgeBricksMakeTheMeasuredValueLarger) {
  brickfmt::LevelGeometry level;
  level.dims = {40, 40, 40};  // one full 32-brick and one of 8 per axis
  level.brick_grid = brickfmt::brick_grid_for(level.dims, {32, 32, 32});
  const std::vector<brickfmt::LevelGeometry> levels{level};
  const double m = ghost_overhead_measured(levels, {32, 32, 32}, 1);
  // Per axis: (34 + 10) stored over 40 inner.
  EXPECT_NEAR(m, std::pow(44.0 / 40.0, 3), 1e-12);
  EXPECT_GT(m, ghost_overhead_formula({32, 32, 32}, 1));
}

TEST(BenchDataError, MaxAbsAndPsnr) {
  const std::vector<float> a{0, 1, 2, 3}, b{0, 1, 2, 3.5f};
  const DataError e = compare_data(a, b, 3.0);
  EXPECT_DOUBLE_EQ(e.max_abs, 0.5);
  EXPECT_NEAR(e.psnr_db, 20 * std::log10(3.0 / std::sqrt(0.25 / 4)), 1e-9);
  EXPECT_TRUE(std::isinf(compare_data(a, a, 3.0).psnr_db));
  const std::vector<float> n1{NAN, 1}, n2{NAN, 1};
  EXPECT_TRUE(std::isinf(compare_data(n1, n2, 1.0).psnr_db));
}

TEST(BenchRecommendation, FastestWithinSizeAndSmallestWithinTime) {
  const std::vector<Candidate> c{{"b16", 120, 30}, {"b32", 100, 20}, {"b64", 90, 25}, {"b128", 80, 40}};
  Recommendation r = recommend(c, 100, 26);
  ASSERT_TRUE(r.fastest_within_size && r.smallest_within_time);
  EXPECT_EQ(*r.fastest_within_size, 1u);   // b32: 20 ms, 100 bytes ≤ 100
  EXPECT_EQ(*r.smallest_within_time, 2u);  // b64: 90 bytes, 25 ms ≤ 26
  r = recommend(c, 50, 10);
  EXPECT_FALSE(r.fastest_within_size);
  EXPECT_FALSE(r.smallest_within_time);
}

TEST(BenchRecommendation, TiesGoToTheSmallerOrFaster) {
  const std::vector<Candidate> c{{"a", 100, 20}, {"b", 90, 20}, {"c", 90, 15}};
  const Recommendation r = recommend(c, 1000, 1000);
  EXPECT_EQ(*r.fastest_within_size, 2u);
  EXPECT_EQ(*r.smallest_within_time, 2u);
}

TEST(BenchBudget, FactorsSizesAndMilliseconds) {
  EXPECT_DOUBLE_EQ(*parse_budget("1.5x", 200, true), 300);
  EXPECT_DOUBLE_EQ(*parse_budget("2MiB", 0, true), 2.0 * 1024 * 1024);
  EXPECT_DOUBLE_EQ(*parse_budget("40ms", 0, false), 40);
  EXPECT_DOUBLE_EQ(*parse_budget("40", 0, false), 40);
  EXPECT_FALSE(parse_budget("x", 1, true));
  EXPECT_FALSE(parse_budget("-1x", 1, true));
  EXPECT_FALSE(parse_budget("fast", 1, false));
}

TEST(BenchSweep, BaseThenOneListAtATime) {
  auto l = parse_sweep("16,64,32", "none,lz4,zstd:1", "0,1", "hilbert");
  ASSERT_TRUE(l);
  const std::vector<Setting> s = sweep_settings(*l, {});
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(s.front().name, "b64 g1 lz4 hilbert");
  // base + 2 other bricks + 2 other codecs + 1 other ghost
  EXPECT_EQ(s.size(), 6u);
  l->full_grid = true;
  EXPECT_EQ(sweep_settings(*l, {}).size(), 3u * 3u * 2u);
  EXPECT_FALSE(parse_sweep("0", "lz4", "1", "hilbert"));
  EXPECT_FALSE(parse_sweep("64", "zfp:accuracy=1", "1", "hilbert"));
  EXPECT_FALSE(parse_sweep("64", "lz4", "5", "hilbert"));
}

}  // namespace
}  // namespace brickbench
