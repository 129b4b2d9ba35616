// read_strided_box: every box and step against the level computed from the
// source, the same through a rebricked view, one decode for a box inside one
// brick's stored box, no reads for skipped or constant bricks, the first
// failing brick's error, and the work spread over more than one thread.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <chrono>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "brickfmt/box_reader.hpp"
#include "brickfmt/builder.hpp"
#include "brickfmt/io.hpp"
#include "memory_source.hpp"

namespace brickfmt {
namespace {

using testing::TempDir;

// A RandomAccessFile over a file's bytes that counts reads and the threads doing
// them, and can be slowed down (so that a second thread surely takes part).
class CountingFile final : public RandomAccessFile {
 public:
  CountingFile(std::vector<std::byte> bytes, std::chrono::microseconds delay = {})
      : inner_(make_memory_file(std::move(bytes), "counted.brick")), delay_(delay) {}
  Status read_at(std::uint64_t offset, std::span<std::byte> out) const override {
    if (delay_.count() > 0) std::this_thread::sleep_for(delay_);
    std::lock_guard<std::mutex> lock(mutex_);
    ++reads_;
    threads_.insert(std::this_thread::get_id());
    return inner_->read_at(offset, out);
  }
  std::uint64_t size() const override { return inner_->size(); }
  const std::string& name() const override { return inner_->name(); }
  std::uint64_t reads() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return reads_;
  }
  std::size_t threads() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return threads_.size();
  }
  void reset() {
    std::lock_guard<std::mutex> lock(mutex_);
    reads_ = 0;
    threads_.clear();
  }

 private:
  std::unique_ptr<RandomAccessFile> inner_;
  std::chrono::microseconds delay_;
  mutable std::mutex mutex_;
  mutable std::uint64_t reads_ = 0;
  mutable std::set<std::thread::id> threads_;
};

std::vector<std::byte> file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::string s((std::istreambuf_iterator<char>(f)), {});
  std::vector<std::byte> b(s.size());
  std::memcpy(b.data(), s.data(), s.size());
  return b;
}

struct Fixture {
  VolumeDesc desc;
  std::vector<std::uint16_t> values;  // level 0, x fastest, 2 components
  std::vector<std::byte> bytes;       // the .brick file
};

// 37×29×23 (prime-ish, edge bricks of every size), 2 components, 8³ bricks, ghost 1;
// the slab z < 9 is constant so that the bricks of z row 0 (ghosts included) are constant.
Fixture make_fixture(const TempDir& tmp, std::uint32_t ghost = 1, ShuffleMode shuffle = ShuffleMode::kOn) {
  Fixture f;
  f.desc.dims = {37, 29, 23};
  f.desc.type = VoxelType::kU16;
  f.desc.components = 2;
  f.values.resize(product(f.desc.dims) * 2);
  std::mt19937 rng(7);
  for (std::uint64_t z = 0; z < f.desc.dims[2]; ++z)
    for (std::uint64_t i = 0; i < f.desc.dims[0] * f.desc.dims[1] * 2; ++i)
      f.values[z * f.desc.dims[0] * f.desc.dims[1] * 2 + i] = z < 9 ? 1234 : static_cast<std::uint16_t>(rng() % 4000);
  testing::MemorySource src(f.desc, testing::to_bytes(f.values));
  BuildOptions opt;
  opt.brick_inner = {8, 8, 8};
  opt.ghost = ghost;
  opt.chain = make_codec_chain(*parse_codec_spec("zstd:1"), shuffle);
  const std::string path = tmp.file("box.brick");
  EXPECT_TRUE(build_file(src, opt, path));
  f.bytes = file_bytes(path);
  return f;
}

std::vector<std::uint16_t> expected_box(const Fixture& f, const StridedBox& b) {
  std::vector<std::uint16_t> out;
  const Vec3u& d = f.desc.dims;
  for (std::uint64_t z = 0; z < b.count[2]; ++z)
    for (std::uint64_t y = 0; y < b.count[1]; ++y)
      for (std::uint64_t x = 0; x < b.count[0]; ++x)
        for (int c = 0; c < 2; ++c) {
          const std::uint64_t vx = b.lo[0] + x * b.step[0], vy = b.lo[1] + y * b.step[1], vz = b.lo[2] + z * b.step[2];
          out.push_back(f.values[((vz * d[1] + vy) * d[0] + vx) * 2 + c]);
        }
  return out;
}

std::vector<std::uint16_t> read(const Reader& r, const StridedBox& b, unsigned threads = 0) {
  std::vector<std::byte> out(b.voxels() * 4);
  Status s = read_strided_box(r, 0, b, out, {threads});
  EXPECT_TRUE(s) << s.message();
  return testing::from_bytes<std::uint16_t>(out);
}

class BoxReaderShuffle : public ::testing::TestWithParam<ShuffleMode> {};
INSTANTIATE_TEST_SUITE_P(ShuffledOrNot, BoxReaderShuffle, ::testing::Values(ShuffleMode::kOn, ShuffleMode::kOff),
                         [](const ::testing::TestParamInfo<ShuffleMode>& p) {
                           return p.param == ShuffleMode::kOn ? "Shuffled" : "Unshuffled";
                         });

TEST_P(BoxReaderShuffle, RandomBoxesAndStepsEqualTheSource) {
  TempDir tmp;
  const Fixture f = make_fixture(tmp, 1, GetParam());
  auto r = Reader::open(make_memory_file(f.bytes));
  ASSERT_TRUE(r);
  BrickCache cache(*r, 64 << 20, CachePolicy::kLru);
  auto view = RebrickedView::create(cache, {3, 5, 4}, 2);
  ASSERT_TRUE(view);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 300; ++trial) {
    StridedBox b;
    for (int a = 0; a < 3; ++a) {
      const std::uint64_t n = f.desc.dims[a];
      b.step[a] = trial % 3 == 0 ? 1 : 1 + rng() % 11;
      b.lo[a] = rng() % n;
      const std::uint64_t most = (n - 1 - b.lo[a]) / b.step[a] + 1;
      b.count[a] = trial % 7 == 0 ? 1 : 1 + rng() % most;  // 1-voxel boxes, brick borders, the volume edge
    }
    const auto want = expected_box(f, b);
    ASSERT_EQ(read(*r, b), want) << "trial " << trial;
    ASSERT_EQ(read(*r, b, 1), want) << "trial " << trial << ", one thread";
    std::vector<std::byte> out(b.voxels() * 4);
    ASSERT_TRUE(read_strided_box(*view, 0, b, out));
    ASSERT_EQ(testing::from_bytes<std::uint16_t>(out), want) << "trial " << trial << ", rebricked";
  }
  // The whole level, and Reader::read_box (which goes through the same code).
  const StridedBox all{{0, 0, 0}, f.desc.dims, {1, 1, 1}};
  EXPECT_EQ(read(*r, all), f.values);
  std::vector<std::byte> whole(f.values.size() * 2);
  ASSERT_TRUE(r->read_box(0, Box{{0, 0, 0}, f.desc.dims}, whole));
  EXPECT_EQ(testing::from_bytes<std::uint16_t>(whole), f.values);
  // Every non-constant brick has the filter bit this run asked for (both paths are covered).
  for (const BrickRecord& rec : r->bricks(0)) {
    if (!rec.is_constant()) {
      EXPECT_EQ((rec.filters & kFilterShuffle) != 0, GetParam() == ShuffleMode::kOn);
    }
  }
}

// Eight-byte scalars, three components: the unshuffle of 24-byte voxels, row runs and steps.
TEST(BoxReader, ShuffledWideVoxels) {
  TempDir tmp;
  VolumeDesc desc;
  desc.dims = {19, 11, 13};
  desc.type = VoxelType::kF64;
  desc.components = 3;
  std::vector<double> v(product(desc.dims) * 3);
  std::mt19937_64 rng(3);
  for (double& x : v) x = std::ldexp(static_cast<double>(rng() % 100000), static_cast<int>(rng() % 40) - 20);
  testing::MemorySource src(desc, testing::to_bytes(v));
  BuildOptions opt;
  opt.brick_inner = {4, 8, 4};
  opt.chain = make_codec_chain(opt.chain.codec, ShuffleMode::kOn);
  ASSERT_TRUE(build_file(src, opt, tmp.file("w.brick")));
  auto r = Reader::open(tmp.file("w.brick"));
  ASSERT_TRUE(r);
  for (int trial = 0; trial < 100; ++trial) {
    StridedBox b;
    for (int a = 0; a < 3; ++a) {
      const std::uint64_t n = desc.dims[a];
      b.step[a] = 1 + rng() % 4;
      b.lo[a] = rng() % n;
      b.count[a] = 1 + rng() % ((n - 1 - b.lo[a]) / b.step[a] + 1);
    }
    std::vector<std::byte> out(b.voxels() * 24);
    ASSERT_TRUE(read_strided_box(*r, 0, b, out));
    const auto got = testing::from_bytes<double>(out);
    std::size_t i = 0;
    for (std::uint64_t z = 0; z < b.count[2]; ++z)
      for (std::uint64_t y = 0; y < b.count[1]; ++y)
        for (std::uint64_t x = 0; x < b.count[0]; ++x)
          for (int c = 0; c < 3; ++c) {
            const std::uint64_t vx = b.lo[0] + x * b.step[0], vy = b.lo[1] + y * b.step[1],
                                vz = b.lo[2] + z * b.step[2];
            ASSERT_EQ(got[i++], v[((vz * desc.dims[1] + vy) * desc.dims[0] + vx) * 3 + c]) << "trial " << trial;
          }
  }
}

TEST(BoxReader, CoarseLevelsEqualReadBrick) {
  TempDir tmp;
  const Fixture f = make_fixture(tmp, 0);
  auto r = Reader::open(make_memory_file(f.bytes));
  ASSERT_TRUE(r);
  for (std::size_t k = 1; k < r->level_count(); ++k) {
    const Vec3u d = r->level(k).dims;
    std::vector<std::byte> got(product(d) * 4), brick;
    ASSERT_TRUE(read_strided_box(*r, k, {{0, 0, 0}, d, {1, 1, 1}}, got));
    const Vec3u g = r->level(k).brick_grid;
    for (std::uint64_t bz = 0; bz < g[2]; ++bz)
      for (std::uint64_t by = 0; by < g[1]; ++by)
        for (std::uint64_t bx = 0; bx < g[0]; ++bx) {
          const Box in = brick_inner_box(d, {8, 8, 8}, {bx, by, bz});
          brick.resize(r->brick_bytes(k, {bx, by, bz}, false));
          ASSERT_TRUE(r->read_brick(k, {bx, by, bz}, brick, false));
          const Vec3u e = in.extent();
          for (std::uint64_t z = 0; z < e[2]; ++z)
            for (std::uint64_t y = 0; y < e[1]; ++y)
              ASSERT_EQ(0, std::memcmp(brick.data() + (z * e[1] + y) * e[0] * 4,
                                       got.data() + (((in.lo[2] + z) * d[1] + in.lo[1] + y) * d[0] + in.lo[0]) * 4,
                                       e[0] * 4));
        }
  }
}

TEST(BoxReader, OneDecodeForABoxInsideOneBrick) {
  TempDir tmp;
  const Fixture f = make_fixture(tmp);
  auto owned = std::make_unique<CountingFile>(f.bytes);
  CountingFile* file = owned.get();
  auto r = Reader::open(std::move(owned));
  ASSERT_TRUE(r);
  file->reset();
  // Inside brick (1,1,2)'s inner box.
  StridedBox b{{9, 10, 17}, {5, 4, 6}, {1, 1, 1}};
  EXPECT_EQ(read(*r, b), expected_box(f, b));
  EXPECT_EQ(file->reads(), 1u);
  // Reaching one voxel into the neighbours on every axis: the ghost shell holds it.
  file->reset();
  b = {{8, 8, 8}, {9, 9, 9}, {1, 1, 1}};
  EXPECT_EQ(read(*r, b), expected_box(f, b));
  EXPECT_EQ(file->reads(), 1u);
  // From the neighbour's side: x 7..15 is in brick 1's stored box (7 is its ghost).
  file->reset();
  b = {{7, 8, 16}, {9, 2, 2}, {1, 1, 1}};
  EXPECT_EQ(read(*r, b), expected_box(f, b));
  EXPECT_EQ(file->reads(), 1u);
  // Two voxels over: two bricks along x.
  file->reset();
  b = {{8, 8, 16}, {10, 2, 2}, {1, 1, 1}};
  EXPECT_EQ(read(*r, b), expected_box(f, b));
  EXPECT_EQ(file->reads(), 2u);
  // Constant bricks (z row 0) are filled without reading anything.
  file->reset();
  b = {{0, 0, 0}, {37, 29, 8}, {1, 1, 1}};
  EXPECT_EQ(read(*r, b), expected_box(f, b));
  EXPECT_EQ(file->reads(), 0u);
  // A step of 16 along x touches bricks 0, 2 and 4 only (x = 0, 16, 32): 3 × 1 × 1 bricks.
  file->reset();
  b = {{0, 9, 9}, {3, 3, 3}, {16, 2, 1}};
  EXPECT_EQ(read(*r, b), expected_box(f, b));
  EXPECT_EQ(file->reads(), 3u);
}

TEST(BoxReader, BricksDecodeOnSeveralThreads) {
  TempDir tmp;
  const Fixture f = make_fixture(tmp);
  auto owned = std::make_unique<CountingFile>(f.bytes, std::chrono::microseconds(3000));
  CountingFile* file = owned.get();
  auto r = Reader::open(std::move(owned));
  ASSERT_TRUE(r);
  tbb::global_control allow(tbb::global_control::max_allowed_parallelism, 4);
  file->reset();
  const StridedBox all{{0, 0, 0}, f.desc.dims, {1, 1, 1}};
  EXPECT_EQ(read(*r, all, 4), f.values);
  EXPECT_GE(file->threads(), 2u) << "the 40 stored bricks were all read by one thread";
  file->reset();
  EXPECT_EQ(read(*r, all, 1), f.values);
  EXPECT_EQ(file->threads(), 1u);
}

TEST(BoxReader, BadRequestsAndTheFirstBrokenBrick) {
  TempDir tmp;
  Fixture f = make_fixture(tmp);
  auto r = Reader::open(make_memory_file(f.bytes));
  ASSERT_TRUE(r);
  std::vector<std::byte> out(4 * 4);
  EXPECT_EQ(read_strided_box(*r, 9, {{0, 0, 0}, {2, 2, 1}, {1, 1, 1}}, out).code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(read_strided_box(*r, 0, {{0, 0, 0}, {2, 2, 1}, {1, 0, 1}}, out).code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(read_strided_box(*r, 0, {{36, 0, 0}, {2, 2, 1}, {1, 1, 1}}, out).code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(read_strided_box(*r, 0, {{0, 0, 0}, {2, 2, 1}, {37, 1, 1}}, out).code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(read_strided_box(*r, 0, {{0, 0, 0}, {2, 2, 2}, {1, 1, 1}}, out).code(), ErrorCode::kInvalidArgument);
  // A step so large that count × step overflows is outside, not a wrap-around.
  EXPECT_EQ(read_strided_box(*r, 0, {{0, 0, 0}, {2, 2, 1}, {1ull << 63, 1, 1}}, out).code(),
            ErrorCode::kInvalidArgument);
  std::vector<std::byte> none;
  EXPECT_TRUE(read_strided_box(*r, 0, {{0, 0, 0}, {0, 2, 1}, {1, 1, 1}}, none));

  // Break the payload of two level-0 bricks: the error names the first in z, y, x order.
  const BrickRecord& b1 = r->brick(0, {1, 1, 1});
  const BrickRecord& b2 = r->brick(0, {3, 2, 2});
  ASSERT_FALSE(b1.is_constant());
  f.bytes[b1.offset + b1.stored_bytes / 2] ^= std::byte{0x40};
  f.bytes[b2.offset + b2.stored_bytes / 2] ^= std::byte{0x40};
  auto bad = Reader::open(make_memory_file(f.bytes));
  ASSERT_TRUE(bad);
  const StridedBox all{{0, 0, 0}, f.desc.dims, {1, 1, 1}};
  std::vector<std::byte> whole(all.voxels() * 4);
  for (int i = 0; i < 5; ++i) {
    Status s = read_strided_box(*bad, 0, all, whole);
    EXPECT_EQ(s.code(), ErrorCode::kCorrupt);
    EXPECT_NE(s.message().find("level 0 brick (1,1,1)"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("offset " + std::to_string(b1.offset)), std::string::npos) << s.message();
  }
}

}  // namespace
}  // namespace brickfmt
