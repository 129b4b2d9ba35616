// Unit tests for brick orders (layout/): every order is a permutation of the grid, Morton
// equals a sort-by-code reference, Hilbert steps between face neighbours (and only rarely
// jumps on odd extents), random is reproducible from its seed, and golden hashes pin each
// curve so that files written today keep their meaning.
#include "brickfmt/layout.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

namespace brickfmt {
namespace {

using Grid = std::array<std::uint64_t, 3>;
constexpr std::array kAllLayouts = {Layout::kScanline, Layout::kMorton, Layout::kHilbert, Layout::kRandom};

std::string grid_name(const Grid& g) {
  return std::to_string(g[0]) + "x" + std::to_string(g[1]) + "x" + std::to_string(g[2]);
}

std::vector<Grid> small_grids() {  // every shape with extents 1..9
  std::vector<Grid> grids;
  for (std::uint64_t z = 1; z <= 9; ++z)
    for (std::uint64_t y = 1; y <= 9; ++y)
      for (std::uint64_t x = 1; x <= 9; ++x) grids.push_back({x, y, z});
  return grids;
}

const std::vector<Grid> kSpecialGrids = {{64, 64, 2},  {1, 1, 1000}, {1000, 1, 1},   {1, 1000, 1},
                                         {17, 1, 13},  {31, 37, 41}, {2, 2, 4096},   {1, 1, 1},
                                         {100, 3, 57}, {5, 128, 2},  {1000, 1000, 3}};

std::vector<Grid> all_test_grids() {
  std::vector<Grid> grids = small_grids();
  grids.insert(grids.end(), kSpecialGrids.begin(), kSpecialGrids.end());
  return grids;
}

std::uint64_t brick_count(const Grid& g) { return g[0] * g[1] * g[2]; }

bool is_permutation_of_grid(const std::vector<std::uint64_t>& order, const Grid& g) {
  if (order.size() != brick_count(g)) return false;
  std::vector<bool> seen(order.size(), false);
  for (std::uint64_t index : order) {
    if (index >= order.size() || seen[index]) return false;
    seen[index] = true;
  }
  return true;
}

std::array<std::int64_t, 3> coords(std::uint64_t index, const Grid& g) {
  return {static_cast<std::int64_t>(index % g[0]), static_cast<std::int64_t>(index / g[0] % g[1]),
          static_cast<std::int64_t>(index / (g[0] * g[1]))};
}

struct StepStats {
  std::uint64_t jumps = 0;        // steps that are not to a face neighbour
  std::int64_t max_distance = 0;  // longest step, Manhattan
};

StepStats measure_steps(const std::vector<std::uint64_t>& order, const Grid& g) {
  StepStats stats;
  for (std::size_t i = 1; i < order.size(); ++i) {
    const auto p = coords(order[i - 1], g);
    const auto q = coords(order[i], g);
    const std::int64_t distance = std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]);
    if (distance != 1) ++stats.jumps;
    stats.max_distance = std::max(stats.max_distance, distance);
  }
  return stats;
}

std::uint64_t count_jumps(const std::vector<std::uint64_t>& order, const Grid& g) {
  return measure_steps(order, g).jumps;
}

// FNV-1a over the little-endian bytes of the order: a compact golden value per curve.
std::uint64_t fnv1a(const std::vector<std::uint64_t>& order) {
  std::uint64_t hash = 0xcbf29ce484222325ull;
  for (std::uint64_t v : order) {
    for (int byte = 0; byte < 8; ++byte) {
      hash ^= (v >> (8 * byte)) & 0xff;
      hash *= 0x100000001b3ull;
    }
  }
  return hash;
}

TEST(LayoutNames, RoundTripAndRejectUnknown) {
  for (Layout layout : kAllLayouts) EXPECT_EQ(parse_layout(layout_name(layout)), layout);
  EXPECT_STREQ(layout_name(Layout::kHilbert), "hilbert");
  EXPECT_EQ(parse_layout("zorder"), std::nullopt);
  EXPECT_EQ(parse_layout(""), std::nullopt);
  EXPECT_STREQ(layout_name(static_cast<Layout>(200)), "unknown");
}

TEST(BrickOrder, PinnedLayoutIds) {  // written into files: must never change
  EXPECT_EQ(static_cast<int>(Layout::kScanline), 0);
  EXPECT_EQ(static_cast<int>(Layout::kMorton), 1);
  EXPECT_EQ(static_cast<int>(Layout::kHilbert), 2);
  EXPECT_EQ(static_cast<int>(Layout::kRandom), 3);
}

TEST(BrickOrder, EmptyForZeroExtentOrOverflow) {
  for (Layout layout : kAllLayouts) {
    EXPECT_TRUE(make_brick_order(layout, {0, 5, 5}).empty());
    EXPECT_TRUE(make_brick_order(layout, {5, 0, 5}).empty());
    EXPECT_TRUE(make_brick_order(layout, {5, 5, 0}).empty());
    EXPECT_TRUE(make_brick_order(layout, {1ull << 32, 1ull << 32, 2}).empty());
  }
  EXPECT_TRUE(make_brick_order(static_cast<Layout>(200), {2, 2, 2}).empty());
}

TEST(BrickOrder, EveryLayoutIsAPermutation) {
  for (const Grid& g : all_test_grids()) {
    for (Layout layout : kAllLayouts) {
      EXPECT_TRUE(is_permutation_of_grid(make_brick_order(layout, g, 7), g))
          << layout_name(layout) << " " << grid_name(g);
    }
  }
}

TEST(ScanlineOrder, IsIdentity) {
  for (const Grid& g : all_test_grids()) {
    std::vector<std::uint64_t> expected(brick_count(g));
    std::iota(expected.begin(), expected.end(), std::uint64_t{0});
    EXPECT_EQ(make_brick_order(Layout::kScanline, g), expected) << grid_name(g);
  }
}

std::uint64_t morton_code(std::uint64_t x, std::uint64_t y, std::uint64_t z) {
  std::uint64_t code = 0;
  for (int bit = 0; bit < 21; ++bit) {
    code |= ((x >> bit) & 1) << (3 * bit);
    code |= ((y >> bit) & 1) << (3 * bit + 1);
    code |= ((z >> bit) & 1) << (3 * bit + 2);
  }
  return code;
}

std::vector<std::uint64_t> morton_by_sort(const Grid& g) {
  std::vector<std::pair<std::uint64_t, std::uint64_t>> keyed;  // (code, scanline index)
  for (std::uint64_t z = 0; z < g[2]; ++z)
    for (std::uint64_t y = 0; y < g[1]; ++y)
      for (std::uint64_t x = 0; x < g[0]; ++x) keyed.emplace_back(morton_code(x, y, z), x + g[0] * (y + g[1] * z));
  std::sort(keyed.begin(), keyed.end());
  std::vector<std::uint64_t> order;
  for (const auto& [code, index] : keyed) order.push_back(index);
  return order;
}

TEST(MortonOrder, EqualsSortByMortonCode) {
  for (const Grid& g : all_test_grids()) {
    EXPECT_EQ(make_brick_order(Layout::kMorton, g), morton_by_sort(g)) << grid_name(g);
  }
}

TEST(MortonOrder, SmallGridByHand) {  // 3x2x2: x bit lowest, then y, then z
  EXPECT_EQ(make_brick_order(Layout::kMorton, {3, 2, 2}),
            (std::vector<std::uint64_t>{0, 1, 3, 4, 6, 7, 9, 10, 2, 5, 8, 11}));
}

TEST(HilbertOrder, PowerOfTwoCubesStepBetweenFaceNeighbours) {
  for (std::uint64_t side = 1; side <= 32; side *= 2) {
    const Grid g{side, side, side};
    const auto order = make_brick_order(Layout::kHilbert, g);
    ASSERT_TRUE(is_permutation_of_grid(order, g)) << grid_name(g);
    EXPECT_EQ(count_jumps(order, g), 0u) << grid_name(g);
    EXPECT_EQ(order.front(), 0u);  // enters at the origin corner
  }
}

TEST(HilbertOrder, EvenShapesStepBetweenFaceNeighbours) {
  for (std::uint64_t z = 2; z <= 12; z += 2)
    for (std::uint64_t y = 2; y <= 12; y += 2)
      for (std::uint64_t x = 2; x <= 12; x += 2) {
        const Grid g{x, y, z};
        EXPECT_EQ(count_jumps(make_brick_order(Layout::kHilbert, g), g), 0u) << grid_name(g);
      }
  for (const Grid g : {Grid{64, 64, 2}, Grid{100, 2, 58}, Grid{2, 2, 4096}, Grid{1000, 1000, 2}})
    EXPECT_EQ(count_jumps(make_brick_order(Layout::kHilbert, g), g), 0u) << grid_name(g);
}

TEST(HilbertOrder, LinesAndSlabsHaveNoJumps) {
  for (const Grid g :
       {Grid{1, 1, 1000}, Grid{1000, 1, 1}, Grid{1, 1000, 1}, Grid{1, 7, 9}, Grid{17, 1, 13}, Grid{9, 5, 1}})
    EXPECT_EQ(count_jumps(make_brick_order(Layout::kHilbert, g), g), 0u) << grid_name(g);
}

TEST(HilbertOrder, OddShapesHaveFewShortJumps) {
  // gilbert3d needs even halves for a face-connected path, so odd extents force some
  // diagonal steps. Measured on extents 1..9: 1.8% of steps, 92% of shapes at <= 5%,
  // longest step 4. The bounds below leave a little room, not a lot.
  std::uint64_t steps = 0;
  std::uint64_t jumps = 0;
  std::uint64_t shapes = 0;
  std::uint64_t shapes_with_few_jumps = 0;
  for (const Grid& g : small_grids()) {
    const auto order = make_brick_order(Layout::kHilbert, g);
    if (order.size() < 2) continue;
    const StepStats stats = measure_steps(order, g);
    EXPECT_LE(stats.max_distance, 4) << grid_name(g);
    steps += order.size() - 1;
    jumps += stats.jumps;
    ++shapes;
    if (stats.jumps * 20 <= order.size() - 1) ++shapes_with_few_jumps;
  }
  EXPECT_LT(jumps * 40, steps) << jumps << " of " << steps;  // < 2.5%
  EXPECT_GE(shapes_with_few_jumps * 10, shapes * 9);         // >= 90% of shapes at <= 5%
  // The rate falls with size (defects sit on sub-block boundaries): 0.54% and 0.39% here.
  for (const Grid g : {Grid{31, 37, 41}, Grid{61, 59, 53}}) {
    const StepStats stats = measure_steps(make_brick_order(Layout::kHilbert, g), g);
    EXPECT_LT(stats.jumps * 100, brick_count(g)) << grid_name(g);  // < 1%
    EXPECT_LE(stats.max_distance, 4) << grid_name(g);
  }
}

TEST(HilbertOrder, SmallGridByHand) {  // 2x2x2: the classic 3D Hilbert cell
  EXPECT_EQ(make_brick_order(Layout::kHilbert, {2, 2, 2}), (std::vector<std::uint64_t>{0, 2, 6, 4, 5, 7, 3, 1}));
}

// Reference copy of the shuffle in spec/FORMAT.md, kept independent of the library.
std::vector<std::uint64_t> shuffle_reference(std::uint64_t n, std::uint64_t seed) {
  std::vector<std::uint64_t> order(n);
  std::iota(order.begin(), order.end(), std::uint64_t{0});
  std::uint64_t state = seed;
  auto next = [&state] {
    state += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  for (std::uint64_t i = n; i-- > 1;) std::swap(order[i], order[next() % (i + 1)]);
  return order;
}

TEST(RandomOrder, MatchesReferenceShuffle) {
  for (const Grid& g : all_test_grids()) {
    for (std::uint64_t seed : {0ull, 1ull, 0xDEADBEEFull}) {
      EXPECT_EQ(make_brick_order(Layout::kRandom, g, seed), shuffle_reference(brick_count(g), seed))
          << grid_name(g) << " seed " << seed;
    }
  }
}

TEST(RandomOrder, ReproducibleAndSeedDependent) {
  const Grid g{17, 5, 3};
  EXPECT_EQ(make_brick_order(Layout::kRandom, g, 42), make_brick_order(Layout::kRandom, g, 42));
  EXPECT_NE(make_brick_order(Layout::kRandom, g, 42), make_brick_order(Layout::kRandom, g, 43));
  EXPECT_NE(make_brick_order(Layout::kRandom, g, 0), make_brick_order(Layout::kScanline, g));
  // From an independent script; spec/FORMAT.md can quote it as a test vector.
  EXPECT_EQ(make_brick_order(Layout::kRandom, {10, 1, 1}, 42),
            (std::vector<std::uint64_t>{0, 9, 5, 8, 6, 4, 7, 2, 1, 3}));
}

// Golden values: a change here changes the meaning of existing files. They were computed
// outside this library: Hilbert from the reference gilbert3d.py enumeration, Morton by
// sorting codes, random by an independent splitmix64/Fisher-Yates script.
TEST(BrickOrder, GoldenHashes) {
  struct Golden {
    Layout layout;
    Grid grid;
    std::uint64_t seed;
    std::uint64_t hash;
  };
  const Golden goldens[] = {
      {Layout::kScanline, {7, 5, 3}, 0, 0x0aa9e7dff053506dull},
      {Layout::kMorton, {7, 5, 3}, 0, 0x0023149792dfe18dull},
      {Layout::kMorton, {31, 37, 41}, 0, 0x5b94f7874ce5be0full},
      {Layout::kMorton, {64, 64, 2}, 0, 0xd58a42763b4f9225ull},
      {Layout::kHilbert, {7, 5, 3}, 0, 0x2bdc3826da78bf6dull},
      {Layout::kHilbert, {12, 12, 12}, 0, 0x974cc9334cda539dull},
      {Layout::kHilbert, {31, 37, 41}, 0, 0xf8e6cb7e756fcac7ull},
      {Layout::kHilbert, {64, 64, 2}, 0, 0xa593e7cf09aa3e65ull},
      {Layout::kHilbert, {100, 3, 57}, 0, 0x3bbe1258eb719e31ull},
      {Layout::kHilbert, {1, 1, 1000}, 0, 0x3a840aab2742da95ull},
      {Layout::kRandom, {7, 5, 3}, 42, 0xc192ea15cedaa02dull},
      {Layout::kRandom, {31, 37, 41}, 0, 0xf8fcd69ed3b8c33bull},
  };
  for (const Golden& golden : goldens) {
    EXPECT_EQ(fnv1a(make_brick_order(golden.layout, golden.grid, golden.seed)), golden.hash)
        << layout_name(golden.layout) << " " << grid_name(golden.grid);
  }
}

}  // namespace
}  // namespace brickfmt
