// The rebricker and the brick cache: rebricked bricks equal natively converted
// ones (voxels, ghosts at borders, min/max records), the two cache policies on
// the dissertation's 10-bricks-in-a-9-brick-cache example, single decoding
// under concurrency, and re-conversion through BrickFileSource.
#include <gtest/gtest.h>

#include <random>
#include <thread>

#include "brickfmt/builder.hpp"
#include "brickfmt/rebrick.hpp"
#include "memory_source.hpp"

namespace brickfmt {
namespace {

using testing::MemorySource;
using testing::TempDir;

std::vector<std::int16_t> make_field(const Vec3u& dims, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<std::int16_t> v(product(dims));
  for (std::size_t i = 0; i < v.size(); ++i) {
    // Smooth with empty regions and noise, so bricks differ and some are constant.
    const std::uint64_t x = i % dims[0], y = (i / dims[0]) % dims[1];
    v[i] = (x < dims[0] / 3) ? 0 : static_cast<std::int16_t>((x * 7 + y * 3) % 200 + rng() % 9 - 100);
  }
  return v;
}

std::string build(const VolumeDesc& desc, const std::vector<std::int16_t>& v, const BuildOptions& opt,
                  const std::string& path) {
  MemorySource src(desc, testing::to_bytes(v));
  auto r = build_file(src, opt, path);
  return r ? "" : r.status().message();
}

TEST(Rebrick, RandomShapesEqualNativeConversion) {
  std::mt19937 rng(2024);
  TempDir tmp;
  for (int round = 0; round < 24; ++round) {
    VolumeDesc desc;
    desc.dims = {5 + rng() % 36, 3 + rng() % 30, 1 + rng() % 25};
    desc.type = VoxelType::kI16;
    const auto v = make_field(desc.dims, round);
    BuildOptions stored;
    stored.brick_inner = {4 + rng() % 13, 4 + rng() % 13, 2 + rng() % 13};
    stored.ghost = rng() % 5;
    stored.chain.codec = *parse_codec_spec(round % 2 ? "lz4" : "zstd:1");
    SubBrickShape small;
    for (int a = 0; a < 3; ++a) small.inner[a] = 1 + rng() % stored.brick_inner[a];
    small.ghost = rng() % 5;
    stored.sub_brick_stats = {small};
    BuildOptions native;
    native.brick_inner = small.inner;
    native.ghost = small.ghost;
    SCOPED_TRACE("round " + std::to_string(round) + " dims " + std::to_string(desc.dims[0]) + "x" +
                 std::to_string(desc.dims[1]) + "x" + std::to_string(desc.dims[2]) + " stored " +
                 std::to_string(stored.brick_inner[0]) + "," + std::to_string(stored.brick_inner[1]) + "," +
                 std::to_string(stored.brick_inner[2]) + " g" + std::to_string(stored.ghost) + " small " +
                 std::to_string(small.inner[0]) + "," + std::to_string(small.inner[1]) + "," +
                 std::to_string(small.inner[2]) + " g" + std::to_string(small.ghost));
    ASSERT_EQ(build(desc, v, stored, tmp.file("big.brick")), "");
    ASSERT_EQ(build(desc, v, native, tmp.file("small.brick")), "");
    auto big = Reader::open(tmp.file("big.brick"));
    auto nat = Reader::open(tmp.file("small.brick"));
    ASSERT_TRUE(big && nat);
    BrickCache cache(*big, 1 << 20, CachePolicy::kLru);
    auto view = RebrickedView::create(cache, small.inner, small.ghost);
    ASSERT_TRUE(view) << view.status().message();
    BrickCache plain_cache(*big, 1 << 20, CachePolicy::kLru);
    auto no_table =
        RebrickedView::create(plain_cache, small.inner, small.ghost == 0 ? 1 : 0);  // no table for this ghost
    ASSERT_TRUE(no_table);
    ASSERT_LE(view->level_count(), nat->level_count());
    for (std::size_t k = 0; k < view->level_count(); ++k) {
      ASSERT_EQ(view->level(k).dims, nat->level(k).dims);
      ASSERT_EQ(view->level(k).brick_grid, nat->level(k).brick_grid);
      const Vec3u g = view->level(k).brick_grid;
      for (std::uint64_t z = 0; z < g[2]; ++z)
        for (std::uint64_t y = 0; y < g[1]; ++y)
          for (std::uint64_t x = 0; x < g[0]; ++x) {
            const Vec3u p{x, y, z};
            for (bool ghosts : {true, false}) {
              std::vector<std::byte> a(view->brick_bytes(k, p, ghosts)), b(nat->brick_bytes(k, p, ghosts));
              ASSERT_EQ(a.size(), b.size());
              ASSERT_TRUE(view->read_brick(k, p, a, ghosts).is_ok());
              ASSERT_TRUE(nat->read_brick(k, p, b, ghosts).is_ok());
              ASSERT_EQ(a, b) << "level " << k << " brick " << x << "," << y << "," << z << " ghosts " << ghosts;
            }
            const BrickRecord& want = nat->brick(k, p);
            const RebrickedRecord rec = view->record(k, p);
            ASSERT_TRUE(rec.exact);
            EXPECT_EQ(rec.min[0], want.min[0]) << "table min, level " << k;
            EXPECT_EQ(rec.max[0], want.max[0]) << "table max, level " << k;
            auto computed = view->exact_record(k, p);
            ASSERT_TRUE(computed);
            EXPECT_EQ(computed->min[0], want.min[0]);
            EXPECT_EQ(computed->max[0], want.max[0]);
            // Without a table the bound is conservative (for the other ghost width).
            const RebrickedRecord loose = no_table->record(k, p);
            auto tight = no_table->exact_record(k, p);
            ASSERT_TRUE(tight);
            EXPECT_FALSE(loose.exact);
            EXPECT_LE(loose.min[0].as<std::int16_t>(), tight->min[0].as<std::int16_t>());
            EXPECT_GE(loose.max[0].as<std::int16_t>(), tight->max[0].as<std::int16_t>());
          }
    }
  }
}

TEST(Rebrick, SizesLargerThanStoredAreRejected) {
  TempDir tmp;
  VolumeDesc desc;
  desc.dims = {20, 20, 20};
  desc.type = VoxelType::kI16;
  BuildOptions opt;
  opt.brick_inner = {8, 8, 8};
  ASSERT_EQ(build(desc, make_field(desc.dims, 1), opt, tmp.file("a.brick")), "");
  auto r = Reader::open(tmp.file("a.brick"));
  ASSERT_TRUE(r);
  BrickCache cache(*r, 1 << 20, CachePolicy::kLru);
  EXPECT_FALSE(RebrickedView::create(cache, {16, 8, 8}, 1));
  EXPECT_FALSE(RebrickedView::create(cache, {8, 8, 8}, 5));
  opt.sub_brick_stats = {{{16, 16, 16}, 1}};
  EXPECT_NE(build(desc, make_field(desc.dims, 1), opt, tmp.file("b.brick")), "");
}

// Dissertation §2.2.3: ten bricks visited in the same order every frame through a
// cache that holds nine. LRU misses every brick every frame; frame-aware does not.
TEST(BrickCache, TenBricksInANineBrickCache) {
  TempDir tmp;
  VolumeDesc desc;
  desc.dims = {40, 4, 4};
  desc.type = VoxelType::kU8;
  std::vector<std::uint8_t> v(product(desc.dims));
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint8_t>(i * 37);
  MemorySource src(desc, testing::to_bytes(v));
  BuildOptions opt;
  opt.brick_inner = {4, 4, 4};
  opt.ghost = 0;
  ASSERT_TRUE(build_file(src, opt, tmp.file("ten.brick")));
  auto r = Reader::open(tmp.file("ten.brick"));
  ASSERT_TRUE(r);
  ASSERT_EQ(r->level(0).brick_grid[0], 10u);
  const std::uint64_t brick = r->brick_bytes(0, {0, 0, 0}, true);
  std::uint64_t lru_misses = 0, aware_misses = 0;
  for (CachePolicy policy : {CachePolicy::kLru, CachePolicy::kFrameAware}) {
    BrickCache cache(*r, 9 * brick, policy);
    for (int frame = 0; frame < 5; ++frame) {
      cache.reset_counters();
      for (std::uint64_t x = 0; x < 10; ++x) ASSERT_TRUE(cache.get(0, {x, 0, 0}));
      cache.end_frame();
      if (frame > 0) (policy == CachePolicy::kLru ? lru_misses : aware_misses) += cache.counters().misses;
      EXPECT_LE(cache.resident_bytes(), 9 * brick);
    }
  }
  EXPECT_EQ(lru_misses, 4u * 10u);   // thrashes: every request of every frame misses
  EXPECT_LE(aware_misses, 4u * 2u);  // at most two misses per frame
}

TEST(BrickCache, ConcurrentRequestsDecodeEachBrickOnce) {
  TempDir tmp;
  VolumeDesc desc;
  desc.dims = {64, 48, 40};
  desc.type = VoxelType::kI16;
  BuildOptions opt;
  opt.brick_inner = {32, 32, 32};
  ASSERT_EQ(build(desc, make_field(desc.dims, 3), opt, tmp.file("c.brick")), "");
  auto r = Reader::open(tmp.file("c.brick"));
  ASSERT_TRUE(r);
  BrickCache cache(*r, 256 << 20, CachePolicy::kFrameAware);
  auto view = RebrickedView::create(cache, {8, 8, 8}, 1);
  ASSERT_TRUE(view);
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      const Vec3u g = view->level(0).brick_grid;
      for (std::uint64_t i = 0; i < product(g); ++i) {
        const std::uint64_t j = (i * 7 + t * 13) % product(g);
        const Vec3u p{j % g[0], (j / g[0]) % g[1], j / g[0] / g[1]};
        std::vector<std::byte> b(view->brick_bytes(0, p, true));
        if (!view->read_brick(0, p, b, true).is_ok()) ++failures;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  const CacheCounters c = cache.counters();
  EXPECT_EQ(c.misses, product(r->level(0).brick_grid));  // each stored brick decoded once
  EXPECT_EQ(c.bytes_decoded, [&] {
    std::uint64_t n = 0;
    for (std::uint64_t z = 0; z < r->level(0).brick_grid[2]; ++z)
      for (std::uint64_t y = 0; y < r->level(0).brick_grid[1]; ++y)
        for (std::uint64_t x = 0; x < r->level(0).brick_grid[0]; ++x) n += r->brick_bytes(0, {x, y, z}, true);
    return n;
  }());
  EXPECT_EQ(c.evictions, 0u);
}

TEST(Rebrick, ReconversionThroughBrickFileSourceEqualsNative) {
  TempDir tmp;
  VolumeDesc desc;
  desc.dims = {45, 37, 29};
  desc.type = VoxelType::kI16;
  const auto v = make_field(desc.dims, 9);
  BuildOptions big;
  big.brick_inner = {32, 32, 32};
  big.ghost = 2;
  ASSERT_EQ(build(desc, v, big, tmp.file("big.brick")), "");
  BuildOptions small;
  small.brick_inner = {8, 16, 8};
  small.ghost = 1;
  small.chain.codec = *parse_codec_spec("zstd:3");
  small.layout = Layout::kMorton;
  ASSERT_EQ(build(desc, v, small, tmp.file("native.brick")), "");
  auto rb = Reader::open(tmp.file("big.brick"));
  ASSERT_TRUE(rb);
  BrickCache cache(*rb, 64 << 20, CachePolicy::kLru);
  BrickFileSource source(cache, 0);
  ASSERT_TRUE(build_file(source, small, tmp.file("rebricked.brick")));
  auto a = Reader::open(tmp.file("native.brick"));
  auto b = Reader::open(tmp.file("rebricked.brick"));
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->level_count(), b->level_count());
  for (std::size_t k = 0; k < a->level_count(); ++k) {
    const auto ra = a->bricks(k), rbk = b->bricks(k);
    ASSERT_EQ(ra.size(), rbk.size());
    for (std::size_t i = 0; i < ra.size(); ++i) {
      EXPECT_EQ(ra[i].min[0], rbk[i].min[0]);
      EXPECT_EQ(ra[i].max[0], rbk[i].max[0]);
      EXPECT_EQ(ra[i].checksum, rbk[i].checksum);  // same bytes stored
    }
  }
}

}  // namespace
}  // namespace brickfmt
