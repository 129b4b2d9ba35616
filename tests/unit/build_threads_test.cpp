// build_file sets no process-wide state: its thread count is its own task arena, so two
// builds with different thread counts can run side by side in one process, and a host
// program's own TBB work keeps its concurrency while a build runs. The bytes never
// depend on any of it.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <condition_variable>
#include <fstream>
#include <iterator>
#include <mutex>
#include <set>
#include <thread>

#include "brickfmt/builder.hpp"
#include "memory_source.hpp"

namespace {

using namespace brickfmt;
using brickfmt::testing::MemorySource;
using brickfmt::testing::TempDir;

VolumeDesc test_volume() {
  VolumeDesc d;
  d.dims = {70, 53, 61};
  d.type = VoxelType::kU16;
  return d;
}

std::vector<std::byte> test_voxels(const VolumeDesc& d) {
  std::vector<std::uint16_t> v(product(d.dims));
  std::uint32_t s = 12345;
  for (std::size_t i = 0; i < v.size(); ++i) {
    s = s * 1664525u + 1013904223u;
    v[i] = static_cast<std::uint16_t>((i % 977) * 31 + (s >> 28));  // smooth with some noise
  }
  return brickfmt::testing::to_bytes(v);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

BuildOptions options_for(unsigned threads) {
  BuildOptions o;
  o.brick_inner = {16, 16, 16};
  o.chain.codec = *parse_codec_spec("zstd:1");
  o.threads = threads;
  return o;
}

std::string build_one(const std::string& path, const BuildOptions& o) {
  const VolumeDesc d = test_volume();
  MemorySource src(d, test_voxels(d));
  auto r = build_file(src, o, path);
  EXPECT_TRUE(r) << r.status().message();
  return read_file(path);
}

TEST(BuildThreads, TwoBuildsAtOnceWithDifferentThreadCounts) {
  TempDir dir;
  const std::string single1 = build_one(dir.file("s1.brick"), options_for(1));
  const std::string single3 = build_one(dir.file("s3.brick"), options_for(3));
  ASSERT_FALSE(single1.empty());
  EXPECT_EQ(single1, single3);
  for (int round = 0; round < 3; ++round) {
    std::string a, b;
    std::thread ta([&] { a = build_one(dir.file("a.brick"), options_for(1)); });
    std::thread tb([&] { b = build_one(dir.file("b.brick"), options_for(3)); });
    ta.join();
    tb.join();
    EXPECT_EQ(a, single1) << "round " << round;
    EXPECT_EQ(b, single1) << "round " << round;
  }
}

// While a one-thread build is running (held inside its progress callback), the host runs
// its own parallel loop: it must still get more than one thread, and TBB's process-wide
// parallelism limit must be what it was before the build.
TEST(BuildThreads, HostTbbWorkIsNotLimitedByABuild) {
  const std::size_t limit_before = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  ASSERT_GE(cores, 2u) << "this test needs two hardware threads to see a second one join";
  TempDir dir;
  const std::string expected = build_one(dir.file("ref.brick"), options_for(1));

  std::mutex m;
  std::condition_variable cv;
  bool building = false, host_done = false;
  std::size_t limit_during = 0;
  BuildOptions o = options_for(1);
  o.progress = [&](const BuildProgress&) {
    std::unique_lock<std::mutex> lock(m);
    if (!building) {
      building = true;
      limit_during = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
      cv.notify_all();
      cv.wait(lock, [&] { return host_done; });
    }
    return true;
  };
  std::string built;
  std::thread builder([&] { built = build_one(dir.file("b.brick"), o); });
  {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return building; });
  }
  // Each iteration waits (up to 20 s) until two different threads are inside the loop.
  std::mutex ids_mutex;
  std::set<std::thread::id> ids;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  tbb::parallel_for(0, 64, 1, [&](int) {
    {
      std::lock_guard<std::mutex> lock(ids_mutex);
      ids.insert(std::this_thread::get_id());
    }
    while (std::chrono::steady_clock::now() < deadline) {
      {
        std::lock_guard<std::mutex> lock(ids_mutex);
        if (ids.size() >= 2) return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  {
    std::lock_guard<std::mutex> lock(m);
    host_done = true;
  }
  cv.notify_all();
  builder.join();
  EXPECT_EQ(limit_during, limit_before);
  EXPECT_GE(ids.size(), 2u) << "the host's parallel_for ran on one thread while the build ran";
  EXPECT_EQ(built, expected);
  EXPECT_EQ(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism), limit_before);
}

}  // namespace
