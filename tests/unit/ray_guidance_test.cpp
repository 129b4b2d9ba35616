// The renderer-independent parts of ray guidance: the level-of-detail rule,
// the lock-free missing-brick set (concurrency, bounded probes), the brick
// pool (budget, pinning, both eviction policies) and the brick sources.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <thread>

#include "brickfmt/brick_source.hpp"
#include "brickfmt/builder.hpp"
#include "brickfmt/ray_guidance.hpp"
#include "memory_source.hpp"

namespace brickfmt {
namespace {

using testing::MemorySource;
using testing::TempDir;

TEST(LevelSelector, IsotropicLevelsCoarsenWithTheFootprint) {
  const auto levels = plan_levels({256, 256, 256}, {1, 1, 1}, {0, 0, 0}, {32, 32, 32});
  ASSERT_EQ(levels.size(), 4u);
  LevelSelector s(levels);
  EXPECT_EQ(s.select(0.0), 0u);
  EXPECT_EQ(s.select(1.99), 0u);
  EXPECT_EQ(s.select(2.0), 1u);  // a level-1 voxel (2 units) is no larger than the pixel
  EXPECT_EQ(s.select(7.9), 2u);
  EXPECT_EQ(s.select(1e9), 3u);
}

TEST(LevelSelector, AnisotropicFewSlicesKeepTheirResolution) {
  // 0.3 × 0.3 × 5 mm MR: the first levels halve only x and y.
  const auto levels = plan_levels({512, 512, 24}, {0.3, 0.3, 5}, {0, 0, 0}, {64, 64, 64});
  ASSERT_GE(levels.size(), 3u);
  ASSERT_EQ(levels[1].factors[2], 1u);
  LevelSelector s(levels);
  // A 1 mm pixel cannot show 0.6 mm in-plane detail: level 1 (0.6, 0.6, 5) is fine,
  // although its z spacing (5 mm, as level 0's) is coarser than the pixel.
  EXPECT_EQ(s.select(0.59), 0u);
  EXPECT_EQ(s.select(1.0), 1u);
  for (std::size_t k = 1; k < levels.size(); ++k) EXPECT_GE(s.threshold(k), s.threshold(k - 1));
}

TEST(MissingBrickSet, ConcurrentInsertsKeepEachKeyOnce) {
  MissingBrickSet set(1024);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&set, t] {
      for (std::uint64_t i = 0; i < 300; ++i) EXPECT_TRUE(set.insert(pack_brick_key(i % 3, (i * 7 + t) % 200)));
    });
  for (auto& th : threads) th.join();
  std::set<std::uint64_t> want;
  for (int t = 0; t < 4; ++t)
    for (std::uint64_t i = 0; i < 300; ++i) want.insert(pack_brick_key(i % 3, (i * 7 + t) % 200));
  const auto got = set.drain();
  EXPECT_EQ(std::set<std::uint64_t>(got.begin(), got.end()), want);
  EXPECT_EQ(got.size(), want.size());
  EXPECT_TRUE(std::is_sorted(got.begin(), got.end()));
  EXPECT_TRUE(set.drain().empty());
}

TEST(MissingBrickSet, AFullSetRefusesWithoutLosingWhatItHolds) {
  MissingBrickSet set(16);
  std::set<std::uint64_t> accepted;
  for (std::uint64_t i = 0; i < 200; ++i)
    if (set.insert(pack_brick_key(0, i))) accepted.insert(pack_brick_key(0, i));
  EXPECT_GT(set.failed_inserts(), 0u);
  EXPECT_EQ(accepted.size(), 16u);
  const auto got = set.drain();
  EXPECT_EQ(std::set<std::uint64_t>(got.begin(), got.end()), accepted);
}

TEST(BrickKey, RoundTripsLevelAndIndex) {
  for (std::uint64_t idx : {std::uint64_t{0}, std::uint64_t{1}, std::uint64_t{1} << 50})
    for (std::size_t k : {0, 1, 191}) {
      const auto key = pack_brick_key(k, idx);
      EXPECT_NE(key, 0u);
      EXPECT_EQ(brick_key_level(key), k);
      EXPECT_EQ(brick_key_index(key), idx);
    }
}

class PoolTest : public ::testing::Test {
 protected:
  void SetUp() override {
    VolumeDesc d;
    d.dims = {32, 16, 16};
    d.type = VoxelType::kU16;
    std::vector<std::uint16_t> v(product(d.dims));
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint16_t>(i * 37 % 5000);
    MemorySource src(d, testing::to_bytes(v));
    BuildOptions o;
    o.brick_inner = {8, 8, 8};
    o.ghost = 1;
    path_ = tmp_.file("pool.brick");
    ASSERT_TRUE(build_file(src, o, path_).is_ok());
    auto r = Reader::open(path_);
    ASSERT_TRUE(r.is_ok());
    reader_ = std::make_unique<Reader>(std::move(*r));
    source_ = make_stored_source(*reader_);
  }
  std::uint64_t brick_bytes(std::size_t k, const Vec3u& pos) { return product(source_->brick_dims(k, pos)) * 4; }
  TempDir tmp_;
  std::string path_;
  std::unique_ptr<Reader> reader_;
  std::unique_ptr<BrickSource> source_;
};

TEST_F(PoolTest, StoredSourceGivesTheDecodedVoxelsAsFloat) {
  std::vector<std::byte> raw(reader_->brick_bytes(0, {1, 1, 0}, true));
  ASSERT_TRUE(reader_->read_brick(0, {1, 1, 0}, raw, true).is_ok());
  std::vector<float> f(product(source_->brick_dims(0, {1, 1, 0})));
  ASSERT_TRUE(source_->read_brick(0, {1, 1, 0}, 0, f).is_ok());
  const auto want = testing::from_bytes<std::uint16_t>(raw);
  ASSERT_EQ(want.size(), f.size());
  const BrickRange r = source_->range(0, {1, 1, 0}, 0);
  for (std::size_t i = 0; i < f.size(); ++i) {
    ASSERT_EQ(f[i], float(want[i]));
    ASSERT_LE(r.min, f[i]);
    ASSERT_GE(r.max, f[i]);
  }
  EXPECT_FALSE(source_->read_brick(0, {1, 1, 0}, 1, f).is_ok());  // no component 1
  EXPECT_EQ(source_->counters().bricks_read, 1u);
}

TEST_F(PoolTest, PinsTheCoarsestLevelAndKeepsToTheBudget) {
  const std::size_t last = source_->level_count() - 1;
  const std::uint64_t coarse = brick_bytes(last, {0, 0, 0});
  const std::uint64_t one = brick_bytes(0, {0, 0, 0});  // interior-sized level-0 brick: 10^3 floats
  BrickPool pool(*source_, 0, coarse + 3 * one, CachePolicy::kFrameAware);
  ASSERT_TRUE(pool.pin_coarsest().is_ok());
  EXPECT_TRUE(pool.resident(last, 0));
  std::vector<std::uint64_t> keys;
  for (std::uint64_t i = 0; i < 8; ++i) keys.push_back(pack_brick_key(0, i));
  for (int frame = 0; frame < 5; ++frame) {
    for (std::uint64_t i = 0; i < 8; ++i) (void)pool.lookup(0, i);
    auto rep = pool.page_in(keys);
    ASSERT_TRUE(rep.is_ok());
    EXPECT_LE(pool.resident_bytes(), pool.budget_bytes());
    EXPECT_TRUE(pool.resident(last, 0)) << "the pinned level was evicted";
    // Three fit; later frames evict the three (all used this frame) for three others.
    EXPECT_EQ(rep->paged, 3u);
    EXPECT_EQ(rep->deferred, frame == 0 ? 5u : 2u);
    EXPECT_EQ(rep->evicted, frame == 0 ? 0u : 3u);
    pool.end_frame();
  }
  BrickPool tiny(*source_, 0, coarse - 1, CachePolicy::kLru);
  EXPECT_EQ(tiny.pin_coarsest().code(), ErrorCode::kOutOfMemory);
}

TEST_F(PoolTest, PoliciesChooseTheirVictims) {
  const std::size_t last = source_->level_count() - 1;
  const std::uint64_t coarse = brick_bytes(last, {0, 0, 0});
  for (CachePolicy policy : {CachePolicy::kLru, CachePolicy::kFrameAware}) {
    SCOPED_TRACE(policy == CachePolicy::kLru ? "lru" : "frame-aware");
    BrickPool pool(*source_, 0, coarse + 3 * brick_bytes(0, {0, 0, 0}), policy);
    ASSERT_TRUE(pool.pin_coarsest().is_ok());
    // Load bricks 0, 1, 2 in that order, one frame each.
    for (std::uint64_t i = 0; i < 3; ++i) {
      const std::uint64_t key = pack_brick_key(0, i);
      ASSERT_TRUE(pool.page_in(std::span(&key, 1)).is_ok());
      pool.end_frame();
    }
    // This frame uses all three: LRU evicts the oldest (0); frame-aware the most recent (2).
    for (std::uint64_t i = 0; i < 3; ++i) ASSERT_NE(pool.lookup(0, i), nullptr);
    const std::uint64_t key = pack_brick_key(0, 3);
    auto rep = pool.page_in(std::span(&key, 1));
    ASSERT_TRUE(rep.is_ok());
    EXPECT_EQ(rep->evicted, 1u);
    EXPECT_TRUE(pool.resident(0, 3));
    EXPECT_EQ(pool.resident(0, 0), policy == CachePolicy::kFrameAware);
    EXPECT_EQ(pool.resident(0, 2), policy == CachePolicy::kLru);
    pool.end_frame();
    // Next frame uses only brick 3 and 1: both policies evict the one not used (LRU among the rest).
    ASSERT_NE(pool.lookup(0, 3), nullptr);
    ASSERT_NE(pool.lookup(0, 1), nullptr);
    const std::uint64_t key4 = pack_brick_key(0, 4);
    ASSERT_TRUE(pool.page_in(std::span(&key4, 1)).is_ok());
    EXPECT_TRUE(pool.resident(0, 1));
    EXPECT_TRUE(pool.resident(0, 3));
    EXPECT_TRUE(pool.resident(0, 4));
    EXPECT_EQ(pool.touched_bricks(), 4u);  // 0..3 were looked up; 4 and the pinned brick were not
  }
}

// Evictions made for a brick that still does not fit are taken back
// (regression: they were kept, emptying the pool for nothing).
TEST(BrickPool, EvictionsForADeferredBrickAreUndone) {
  TempDir tmp;
  VolumeDesc d;
  d.dims = {20, 8, 8};  // bricks of 8: two of 10x10x10 stored voxels, one edge brick of 6x10x10
  d.type = VoxelType::kU8;
  std::vector<std::byte> bytes(product(d.dims));
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = std::byte(i % 251);
  MemorySource varied(d, bytes);
  BuildOptions o;
  o.brick_inner = {8, 8, 8};
  ASSERT_TRUE(build_file(varied, o, tmp.file("e.brick")).is_ok());
  auto r = Reader::open(tmp.file("e.brick"));
  ASSERT_TRUE(r.is_ok());
  auto source = make_stored_source(*r);
  const std::size_t last = source->level_count() - 1;
  const std::uint64_t coarse = product(source->brick_dims(last, {0, 0, 0})) * 4;
  ASSERT_EQ(product(source->brick_dims(0, {2, 0, 0})), 600u);
  BrickPool pool(*source, 0, coarse + 1600 * 4, CachePolicy::kFrameAware);
  ASSERT_TRUE(pool.pin_coarsest().is_ok());
  const std::uint64_t edge = pack_brick_key(0, 2);
  ASSERT_TRUE(pool.page_in(std::span(&edge, 1)).is_ok());
  pool.end_frame();
  ASSERT_NE(pool.lookup(0, 2), nullptr);  // used in this frame
  const std::vector<std::uint64_t> keys{pack_brick_key(0, 0), pack_brick_key(0, 1)};
  auto rep = pool.page_in(keys);
  ASSERT_TRUE(rep.is_ok());
  EXPECT_TRUE(pool.resident(0, 0));
  EXPECT_FALSE(pool.resident(0, 1));
  EXPECT_TRUE(pool.resident(0, 2)) << "evicted for a brick that was deferred anyway";
  EXPECT_EQ(rep->deferred, 1u);
  EXPECT_EQ(rep->evicted, 0u);
}

TEST_F(PoolTest, InvalidKeysAreIgnored) {
  BrickPool pool(*source_, 0, 1 << 20, CachePolicy::kLru);
  const std::vector<std::uint64_t> keys{0, pack_brick_key(0, 1u << 20), pack_brick_key(100, 0), pack_brick_key(0, 1)};
  auto rep = pool.page_in(keys);
  ASSERT_TRUE(rep.is_ok());
  EXPECT_EQ(rep->requested, 1u);
  EXPECT_EQ(rep->paged, 1u);
}

}  // namespace
}  // namespace brickfmt
