// Every concurrent part under load, for the ThreadSanitizer phase of scripts/test.sh
// (and every other build): 8 threads read random bricks, small rebricked bricks
// and boxes through one BrickCache a tenth of the working set (so it evicts all the
// time) and straight from the Reader; 8 threads render frames against a BrickPool a
// tenth of the file with a shared MissingBrickSet; the builder converts with 8
// threads. Every result is compared with what single-threaded reads give.
// BRICKFMT_STRESS_SECONDS sets the seconds per test (3).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <random>
#include <thread>

#include "brickfmt/brick_source.hpp"
#include "brickfmt/builder.hpp"
#include "brickfmt/ray_guidance.hpp"
#include "brickfmt/rebrick.hpp"
#include "memory_source.hpp"

namespace brickfmt {
namespace {

using testing::MemorySource;
using testing::TempDir;

constexpr int kThreads = 8;

double stress_seconds() {
  const char* s = std::getenv("BRICKFMT_STRESS_SECONDS");
  return s ? std::atof(s) : 3.0;
}

// The first failure any thread saw (threads must not call gtest's asserts).
class Failures {
 public:
  void add(const std::string& what) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (first_.empty()) first_ = what;
    ++count_;
  }
  std::string report() const { return count_ ? std::to_string(count_) + " failures, first: " + first_ : ""; }

 private:
  std::mutex mutex_;
  std::string first_;
  int count_ = 0;
};

// Runs `body(thread, rng)` on kThreads threads until the time is up.
template <class Body>
void hammer(double seconds, Body body) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      std::mt19937_64 rng(1000 + t);
      while (std::chrono::steady_clock::now() < end) body(t, rng);
    });
  }
  for (auto& th : threads) th.join();
}

class StressTest : public ::testing::Test {
 protected:
  void SetUp() override {
    VolumeDesc d;
    d.dims = {90, 77, 61};  // odd sizes: edge bricks of every shape
    d.type = VoxelType::kU16;
    std::vector<std::uint16_t> v(product(d.dims));
    std::mt19937 rng(5);
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::uint64_t x = i % d.dims[0], z = i / d.dims[0] / d.dims[1];
      v[i] = x < 20 ? 7 : static_cast<std::uint16_t>((x * 13 + z * 5) % 3000 + rng() % 50);  // some constant bricks
    }
    MemorySource src(d, testing::to_bytes(v));
    BuildOptions o;
    o.brick_inner = {16, 16, 16};
    o.ghost = 2;
    o.chain.codec = *parse_codec_spec("zstd:1");
    o.sub_brick_stats = {{{8, 8, 8}, 1}};
    o.threads = 2;
    path_ = tmp_.file("stress.brick");
    ASSERT_TRUE(build_file(src, o, path_).is_ok());
    auto r = Reader::open(path_);
    ASSERT_TRUE(r.is_ok()) << r.status().message();
    reader_ = std::make_unique<Reader>(std::move(*r));
    // Single-threaded reference: every level, read whole.
    for (std::size_t k = 0; k < reader_->level_count(); ++k) {
      const Vec3u dims = reader_->level(k).dims;
      std::vector<std::byte> level(product(dims) * 2);
      ASSERT_TRUE(reader_->read_box(k, Box{{0, 0, 0}, dims}, level).is_ok());
      levels_.push_back(testing::from_bytes<std::uint16_t>(level));
      const Vec3u g = reader_->level(k).brick_grid;
      for (std::uint64_t i = 0; i < product(g); ++i)
        working_set_ += reader_->brick_bytes(k, {i % g[0], i / g[0] % g[1], i / g[0] / g[1]}, true);
    }
  }

  // The stored box of a brick of `inner` and `ghost` (clamped at the border), from the reference.
  std::vector<std::uint16_t> expected_box(std::size_t k, const Vec3u& inner, std::uint64_t ghost,
                                          const Vec3u& pos) const {
    const Vec3u dims = reader_->level(k).dims;
    const Vec3u sd = brick_stored_dims(dims, inner, static_cast<std::uint32_t>(ghost), pos);
    std::vector<std::uint16_t> out(product(sd));
    auto clamp = [](std::int64_t v, std::uint64_t n) {
      return static_cast<std::uint64_t>(std::min<std::int64_t>(std::max<std::int64_t>(v, 0), std::int64_t(n) - 1));
    };
    for (std::uint64_t z = 0; z < sd[2]; ++z)
      for (std::uint64_t y = 0; y < sd[1]; ++y)
        for (std::uint64_t x = 0; x < sd[0]; ++x) {
          const std::uint64_t lx = clamp(std::int64_t(pos[0] * inner[0] + x) - std::int64_t(ghost), dims[0]);
          const std::uint64_t ly = clamp(std::int64_t(pos[1] * inner[1] + y) - std::int64_t(ghost), dims[1]);
          const std::uint64_t lz = clamp(std::int64_t(pos[2] * inner[2] + z) - std::int64_t(ghost), dims[2]);
          out[(z * sd[1] + y) * sd[0] + x] = levels_[k][(lz * dims[1] + ly) * dims[0] + lx];
        }
    return out;
  }

  static Vec3u random_pos(const Vec3u& grid, std::mt19937_64& rng) {
    return {rng() % grid[0], rng() % grid[1], rng() % grid[2]};
  }

  TempDir tmp_;
  std::string path_;
  std::unique_ptr<Reader> reader_;
  std::vector<std::vector<std::uint16_t>> levels_;
  std::uint64_t working_set_ = 0;
};

TEST_F(StressTest, CacheRebrickedViewAndReaderUnderEightThreads) {
  BrickCache cache(*reader_, working_set_ / 10, CachePolicy::kFrameAware);
  auto view = RebrickedView::create(cache, {8, 8, 8}, 1);    // with a stored table
  auto other = RebrickedView::create(cache, {5, 7, 16}, 3);  // without: generated and bounded
  ASSERT_TRUE(view.is_ok() && other.is_ok());
  const std::size_t levels = reader_->level_count();
  Failures failures;
  std::atomic<std::uint64_t> operations{0};
  hammer(stress_seconds(), [&](int t, std::mt19937_64& rng) {
    const std::size_t k = rng() % levels;
    const int op = static_cast<int>(rng() % 6);
    if (op == 0) {  // a stored brick through the cache
      const Vec3u pos = random_pos(reader_->level(k).brick_grid, rng);
      auto b = cache.get(k, pos);
      if (!b) return failures.add(b.status().message());
      const auto want = expected_box(k, reader_->description().brick_inner, reader_->description().ghost, pos);
      if ((*b)->data.size() != want.size() * 2 || std::memcmp((*b)->data.data(), want.data(), want.size() * 2) != 0)
        failures.add("cache brick differs");
    } else if (op == 1 || op == 2) {  // a small brick of either view
      const RebrickedView& v = op == 1 ? *view : *other;
      const Vec3u pos = random_pos(v.level(k).brick_grid, rng);
      std::vector<std::byte> out(v.brick_bytes(k, pos, true));
      if (Status s = v.read_brick(k, pos, out, true); !s) return failures.add(s.message());
      const auto want = expected_box(k, v.brick_inner(), v.ghost(), pos);
      if (std::memcmp(out.data(), want.data(), out.size()) != 0) failures.add("rebricked brick differs");
      const RebrickedRecord rec = v.record(k, pos);
      const auto [lo, hi] = std::minmax_element(want.begin(), want.end());
      if (rec.min[0].as<std::uint16_t>() > *lo || rec.max[0].as<std::uint16_t>() < *hi)
        failures.add("rebricked record does not bound the brick");
    } else if (op == 3) {  // a box straight from the reader
      const Vec3u dims = reader_->level(k).dims;
      Box box;
      for (int a = 0; a < 3; ++a) {
        box.lo[a] = rng() % dims[a];
        box.hi[a] = box.lo[a] + 1 + rng() % std::min<std::uint64_t>(dims[a] - box.lo[a], 40);
      }
      std::vector<std::byte> out(box.voxels() * 2);
      if (Status s = reader_->read_box(k, box, out); !s) return failures.add(s.message());
      const auto got = testing::from_bytes<std::uint16_t>(out);
      const Vec3u e = box.extent();
      for (std::uint64_t z = 0; z < e[2]; ++z)
        for (std::uint64_t y = 0; y < e[1]; ++y)
          for (std::uint64_t x = 0; x < e[0]; ++x)
            if (got[(z * e[1] + y) * e[0] + x] !=
                levels_[k][((box.lo[2] + z) * dims[1] + box.lo[1] + y) * dims[0] + box.lo[0] + x])
              return failures.add("read_box differs");
    } else if (op == 4) {  // a stored brick straight from the reader
      const Vec3u pos = random_pos(reader_->level(k).brick_grid, rng);
      std::vector<std::byte> out(reader_->brick_bytes(k, pos, true));
      if (Status s = reader_->read_brick(k, pos, out, true); !s) return failures.add(s.message());
      const auto want = expected_box(k, reader_->description().brick_inner, reader_->description().ghost, pos);
      if (std::memcmp(out.data(), want.data(), out.size()) != 0) failures.add("read_brick differs");
    } else if (t == 0) {  // frame boundaries and counters while the others read
      cache.end_frame();
      (void)cache.counters();
      (void)cache.resident_bytes();
    }
    operations.fetch_add(1, std::memory_order_relaxed);
  });
  EXPECT_EQ(failures.report(), "");
  EXPECT_GT(cache.counters().evictions, 0u) << "the cache never evicted: the test did not stress it";
  EXPECT_LE(cache.resident_bytes(), working_set_ / 10 + reader_->brick_bytes(0, {0, 0, 0}, true));
  std::printf("  %llu operations, %llu evictions\n", (unsigned long long)operations.load(),
              (unsigned long long)cache.counters().evictions);
}

// Regression (found by the test above): a thread waiting for a brick another thread
// was loading got "brick left the cache while loading" (kInternal) when the brick was
// evicted between the end of its load and the waiter waking up. With a budget below one
// brick every call evicts, so the window is hit within a few thousand calls.
TEST_F(StressTest, AWaiterWhoseBrickWasEvictedLoadsItAgain) {
  BrickCache cache(*reader_, 1, CachePolicy::kLru);
  Failures failures;
  hammer(std::min(1.0, stress_seconds()), [&](int t, std::mt19937_64& rng) {
    const Vec3u pos{rng() % 2, 0, static_cast<std::uint64_t>(t % 2)};
    auto b = cache.get(0, pos);
    if (!b) return failures.add(b.status().message());
    const auto want = expected_box(0, reader_->description().brick_inner, reader_->description().ghost, pos);
    if (std::memcmp((*b)->data.data(), want.data(), want.size() * 2) != 0) failures.add("cache brick differs");
  });
  EXPECT_EQ(failures.report(), "");
}

TEST_F(StressTest, PoolFramesWithEightRenderingThreads) {
  auto source = make_stored_source(*reader_);
  std::uint64_t total = 0;
  for (std::size_t k = 0; k < reader_->level_count(); ++k) {
    const Vec3u g = reader_->level(k).brick_grid;
    for (std::uint64_t i = 0; i < product(g); ++i)
      total += product(source->brick_dims(k, {i % g[0], i / g[0] % g[1], i / g[0] / g[1]})) * sizeof(float);
  }
  BrickPool pool(*source, 0, total / 10, CachePolicy::kFrameAware);
  ASSERT_TRUE(pool.pin_coarsest().is_ok());
  MissingBrickSet missing(256);
  Failures failures;
  std::uint64_t paged = 0, frames = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(stress_seconds());
  while (std::chrono::steady_clock::now() < end) {
    // A frame: rays on 8 threads look bricks up, check the resident ones, report the missing.
    hammer(0.02, [&](int, std::mt19937_64& rng) {
      const std::size_t k = rng() % reader_->level_count();
      const Vec3u g = reader_->level(k).brick_grid;
      const Vec3u pos = random_pos(g, rng);
      const std::uint64_t index = brick_scanline_index(g, pos);
      const float* v = pool.lookup(k, index);
      if (v == nullptr) {
        missing.insert(pack_brick_key(k, index));
        return;
      }
      const auto want = expected_box(k, reader_->description().brick_inner, reader_->description().ghost, pos);
      for (std::size_t i = 0; i < want.size(); i += 97)
        if (v[i] != float(want[i])) return failures.add("pool brick differs");
    });
    // Between frames, on this thread only: page in what was missed.
    auto report = pool.page_in(missing.drain());
    ASSERT_TRUE(report.is_ok()) << report.status().message();
    paged += report->paged;
    pool.end_frame();
    ++frames;
    ASSERT_LE(pool.resident_bytes(), pool.budget_bytes());
  }
  EXPECT_EQ(failures.report(), "");
  EXPECT_GT(paged, 0u);
  std::printf("  %llu frames, %llu bricks paged\n", (unsigned long long)frames, (unsigned long long)paged);
}

TEST_F(StressTest, BuilderWithEightThreadsWritesTheSameBytes) {
  VolumeDesc d = reader_->description().volume;
  d.dims = reader_->level(0).dims;
  std::vector<std::byte> level0(levels_[0].size() * 2);
  std::memcpy(level0.data(), levels_[0].data(), level0.size());
  std::uint64_t spilled = 0;
  auto build_with = [&](unsigned threads, const std::string& name) {
    MemorySource src(d, level0);
    BuildOptions o;
    o.brick_inner = {16, 8, 16};
    o.chain.codec = *parse_codec_spec("lz4");
    o.threads = threads;
    o.memory_budget = estimate_build_memory(d, o) + (256u << 10);  // the stager spills almost everything
    auto r = build_file(src, o, tmp_.file(name));
    EXPECT_TRUE(r.is_ok()) << r.status().message();
    if (r.is_ok()) spilled = r->spilled_bytes;
    std::ifstream f(tmp_.file(name), std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), {});
  };
  const std::string one = build_with(1, "one.brick");
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(stress_seconds());
  int runs = 0;
  do {
    ASSERT_EQ(build_with(kThreads, "eight.brick"), one) << "run " << runs;
    ++runs;
  } while (std::chrono::steady_clock::now() < end);
  EXPECT_GT(spilled, 0u) << "the builds did not spill: the stager's file path was not exercised";
  std::printf("  %d eight-thread builds\n", runs);
}

}  // namespace
}  // namespace brickfmt
