// Round trips through build_file and Reader: level 0 byte for byte, every
// coarse level against the reference exact mean, ghosts against a clamped
// reference, for every voxel type, codec and layout.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <limits>
#include <random>
#include <thread>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "memory_source.hpp"

namespace brickfmt {
namespace {

using testing::MemorySource;
using testing::TempDir;

template <class T>
std::vector<T> make_values(std::uint64_t n, std::uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<T> v(n);
  for (std::uint64_t i = 0; i < n; ++i) {
    if constexpr (std::is_floating_point_v<T>) {
      v[i] = static_cast<T>(std::sin(static_cast<double>(i) * 0.01) * 1000.0 + (rng() % 1000) * 0.001);
    } else {
      // smooth part + noise, spread over the type's range
      const double smooth = (std::sin(static_cast<double>(i) * 0.003) + 1.0) / 2.0;
      const double lo = static_cast<double>(std::numeric_limits<T>::lowest());
      const double hi = static_cast<double>(std::numeric_limits<T>::max());
      double x = lo + (hi - lo) * smooth * 0.9;
      v[i] = static_cast<T>(std::clamp(x, lo, hi * 0.99));
      if (i % 7 == 0) v[i] = static_cast<T>(rng());
    }
  }
  return v;
}

template <class T>
VoxelType type_of() {
  if constexpr (std::is_same_v<T, std::uint8_t>) return VoxelType::kU8;
  if constexpr (std::is_same_v<T, std::int8_t>) return VoxelType::kI8;
  if constexpr (std::is_same_v<T, std::uint16_t>) return VoxelType::kU16;
  if constexpr (std::is_same_v<T, std::int16_t>) return VoxelType::kI16;
  if constexpr (std::is_same_v<T, std::uint32_t>) return VoxelType::kU32;
  if constexpr (std::is_same_v<T, std::int32_t>) return VoxelType::kI32;
  if constexpr (std::is_same_v<T, std::uint64_t>) return VoxelType::kU64;
  if constexpr (std::is_same_v<T, std::int64_t>) return VoxelType::kI64;
  if constexpr (std::is_same_v<T, float>) return VoxelType::kF32;
  return VoxelType::kF64;
}

template <class T>
bool same_bits(T a, T b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// Builds, then checks level 0, every coarse level and a sample of bricks with ghosts.
template <class T>
void check_round_trip(const Vec3u& dims, std::uint32_t comps, const Vec3d& spacing, BuildOptions opt,
                      const std::vector<T>& values) {
  VolumeDesc desc;
  desc.dims = dims;
  desc.type = type_of<T>();
  desc.components = comps;
  desc.spacing = spacing;
  MemorySource source(desc, testing::to_bytes(values));
  TempDir tmp;
  const std::string path = tmp.file("out.brick");
  auto report = build_file(source, opt, path);
  ASSERT_TRUE(report) << report.status().message();
  EXPECT_EQ(source.calls, static_cast<int>(dims[2]));  // each slice read exactly once
  auto reader = Reader::open(path);
  ASSERT_TRUE(reader) << reader.status().message();
  const auto& d = reader->description();
  ASSERT_EQ(d.levels.size(), report->description.levels.size());
  for (std::size_t k = 0; k < reader->level_count(); ++k) {
    const LevelGeometry& lv = reader->level(k);
    std::vector<std::byte> got(product(lv.dims) * comps * sizeof(T));
    ASSERT_TRUE(reader->read_box(k, Box{{0, 0, 0}, lv.dims}, got).is_ok());
    const auto got_v = testing::from_bytes<T>(got);
    std::vector<T> want;
    if (k == 0) {
      want = values;
    } else if (opt.downsample == DownsampleFilter::kMean) {
      want = testing::reference_mean_level<T>(values, dims, comps, lv.factors, lv.dims);
    } else {
      continue;
    }
    ASSERT_EQ(got_v.size(), want.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      ASSERT_TRUE(same_bits(got_v[i], want[i]) || (std::isnan(double(got_v[i])) && std::isnan(double(want[i]))))
          << "level " << k << " voxel " << i << ": got " << +got_v[i] << " want " << +want[i];
    }
    // Bricks with ghosts equal the clamped reference.
    const Vec3u grid = lv.brick_grid;
    for (std::uint64_t bz = 0; bz < grid[2]; ++bz)
      for (std::uint64_t by = 0; by < grid[1]; ++by)
        for (std::uint64_t bx = 0; bx < grid[0]; ++bx) {
          const Vec3u pos{bx, by, bz};
          std::vector<std::byte> b(reader->brick_bytes(k, pos, true));
          ASSERT_TRUE(reader->read_brick(k, pos, b, true).is_ok());
          const auto bv = testing::from_bytes<T>(b);
          const Vec3u sd = reader->brick_dims(k, pos, true);
          const std::int64_t g = d.ghost;
          std::size_t i = 0;
          for (std::uint64_t z = 0; z < sd[2]; ++z)
            for (std::uint64_t y = 0; y < sd[1]; ++y)
              for (std::uint64_t x = 0; x < sd[0]; ++x)
                for (std::uint32_t c = 0; c < comps; ++c, ++i) {
                  auto cl = [](std::int64_t v, std::uint64_t n) {
                    return static_cast<std::uint64_t>(std::clamp<std::int64_t>(v, 0, static_cast<std::int64_t>(n) - 1));
                  };
                  const std::uint64_t xx = cl(std::int64_t(bx * d.brick_inner[0] + x) - g, lv.dims[0]);
                  const std::uint64_t yy = cl(std::int64_t(by * d.brick_inner[1] + y) - g, lv.dims[1]);
                  const std::uint64_t zz = cl(std::int64_t(bz * d.brick_inner[2] + z) - g, lv.dims[2]);
                  const T w = got_v[((zz * lv.dims[1] + yy) * lv.dims[0] + xx) * comps + c];
                  ASSERT_TRUE(same_bits(bv[i], w))
                      << "ghost mismatch level " << k << " brick " << bx << "," << by << "," << bz;
                }
        }
  }
}

template <class T>
class RoundTripTyped : public ::testing::Test {};
using AllTypes = ::testing::Types<std::uint8_t, std::int8_t, std::uint16_t, std::int16_t, std::uint32_t, std::int32_t,
                                  std::uint64_t, std::int64_t, float, double>;
TYPED_TEST_SUITE(RoundTripTyped, AllTypes);

TYPED_TEST(RoundTripTyped, EveryCodecAndLayoutOddSizes) {
  using T = TypeParam;
  const Vec3u dims{13, 11, 9};
  const auto values = make_values<T>(product(dims) * 2, 7);
  const char* codecs[] = {"none", "lz4", "lz4hc:4", "zstd:1", "bzip2:1"};
  const Layout layouts[] = {Layout::kScanline, Layout::kMorton, Layout::kHilbert, Layout::kRandom};
  int i = 0;
  for (const char* c : codecs) {
    for (Layout l : layouts) {
      BuildOptions opt;
      opt.chain.codec = *parse_codec_spec(c);
      opt.layout = l;
      opt.layout_seed = 99;
      opt.brick_inner = {4, 5, 3};
      opt.ghost = static_cast<std::uint32_t>(i++ % 3);
      opt.threads = 2;
      SCOPED_TRACE(std::string(c) + " " + layout_name(l));
      check_round_trip<T>(dims, 2, {1, 1, 1}, opt, values);
    }
  }
}

TEST(RoundTrip, AnisotropicScheduleAndExactMean) {
  const Vec3u dims{40, 36, 7};
  const auto values = make_values<std::uint16_t>(product(dims), 3);
  BuildOptions opt;
  opt.brick_inner = {8, 8, 8};
  opt.ghost = 2;
  check_round_trip<std::uint16_t>(dims, 1, {0.3, 0.3, 5.0}, opt, values);
}

TEST(RoundTrip, OneVoxelAndOneSlice) {
  BuildOptions opt;
  opt.brick_inner = {4, 4, 4};
  check_round_trip<float>({1, 1, 1}, 1, {1, 1, 1}, opt, {42.5f});
  check_round_trip<std::int16_t>({9, 7, 1}, 1, {1, 1, 1}, opt, make_values<std::int16_t>(63, 1));
  check_round_trip<std::uint8_t>({1, 1, 23}, 3, {1, 1, 1}, opt, make_values<std::uint8_t>(69, 2));
}

TEST(RoundTrip, BrickLargerThanVolumeAndGhostWiderThanVolume) {
  BuildOptions opt;
  opt.brick_inner = {64, 64, 64};
  opt.ghost = 4;
  check_round_trip<std::uint16_t>({3, 2, 2}, 1, {1, 1, 1}, opt, make_values<std::uint16_t>(12, 5));
  opt.brick_inner = {1, 1, 1};
  opt.ghost = 4;
  check_round_trip<std::uint16_t>({3, 2, 5}, 1, {1, 1, 1}, opt, make_values<std::uint16_t>(30, 5));
}

TEST(RoundTrip, IntegerExtremesMeanExactly) {
  // int64/uint64 limits: sums far beyond 64 bits, rounded half to even.
  const Vec3u dims{4, 4, 4};
  std::vector<std::int64_t> v(64);
  for (std::size_t i = 0; i < v.size(); ++i) {
    v[i] = (i % 3 == 0) ? std::numeric_limits<std::int64_t>::max()
                        : (i % 3 == 1 ? std::numeric_limits<std::int64_t>::min() : -1);
  }
  BuildOptions opt;
  opt.brick_inner = {2, 2, 2};
  check_round_trip<std::int64_t>(dims, 1, {1, 1, 1}, opt, v);
  std::vector<std::uint64_t> u(64, std::numeric_limits<std::uint64_t>::max());
  u[5] = 0;
  check_round_trip<std::uint64_t>(dims, 1, {1, 1, 1}, opt, u);
}

TEST(RoundTrip, HalfToEvenOnIntegers) {
  // 2x1x1 footprints: (1+2)/2 = 1.5 → 2, (2+3)/2 = 2.5 → 2, (-1+-2)/2 = -1.5 → -2, (-2+-3)/2 → -2.
  std::vector<std::int32_t> v{1, 2, 2, 3, -1, -2, -2, -3};
  VolumeDesc desc;
  desc.dims = {8, 1, 1};
  desc.type = VoxelType::kI32;
  MemorySource source(desc, testing::to_bytes(v));
  TempDir tmp;
  BuildOptions opt;
  opt.brick_inner = {4, 1, 1};
  ASSERT_TRUE(build_file(source, opt, tmp.file("a.brick")));
  auto r = Reader::open(tmp.file("a.brick"));
  ASSERT_TRUE(r);
  std::vector<std::byte> b(16);
  ASSERT_TRUE(r->read_box(1, Box{{0, 0, 0}, {4, 1, 1}}, b).is_ok());
  EXPECT_EQ(testing::from_bytes<std::int32_t>(b), (std::vector<std::int32_t>{2, 2, -2, -2}));
}

TEST(RoundTrip, FloatSpecials) {
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float fmax = std::numeric_limits<float>::max();
  const float sub = std::numeric_limits<float>::denorm_min();
  // Pairs along x: mean of (FLT_MAX, FLT_MAX) must stay FLT_MAX (no overflow), (inf, 1) = inf,
  // (inf, -inf) = nan, (nan, 1) = nan, (sub, sub) = sub, (-0, -0) = -0.
  std::vector<float> v{fmax, fmax, inf, 1.0f, inf, -inf, nan, 1.0f, sub, sub, -0.0f, -0.0f, sub, 0.0f, -fmax, -fmax};
  VolumeDesc desc;
  desc.dims = {16, 1, 1};
  desc.type = VoxelType::kF32;
  MemorySource source(desc, testing::to_bytes(v));
  TempDir tmp;
  BuildOptions opt;
  opt.brick_inner = {8, 1, 1};
  ASSERT_TRUE(build_file(source, opt, tmp.file("f.brick")));
  auto r = Reader::open(tmp.file("f.brick"));
  ASSERT_TRUE(r);
  std::vector<std::byte> b(8 * 4);
  ASSERT_TRUE(r->read_box(1, Box{{0, 0, 0}, {8, 1, 1}}, b).is_ok());
  const auto m = testing::from_bytes<float>(b);
  EXPECT_EQ(m[0], fmax);
  EXPECT_EQ(m[1], inf);
  EXPECT_TRUE(std::isnan(m[2]));
  EXPECT_TRUE(std::isnan(m[3]));
  EXPECT_EQ(m[4], sub);
  EXPECT_TRUE(m[5] == 0.0f && std::signbit(m[5]));
  EXPECT_EQ(m[6], 0.0f);  // (denorm_min + 0) / 2 rounds to even: 0
  EXPECT_EQ(m[7], -fmax);
  // Brick min/max ignore NaN.
  const BrickRecord& rec = r->brick(0, {0, 0, 0});
  EXPECT_EQ(rec.max[0].as<float>(), inf);
  EXPECT_EQ(rec.min[0].as<float>(), -inf);
}

TEST(RoundTrip, DoubleExtremesNoOverflow) {
  const double dmax = std::numeric_limits<double>::max();
  const double sub = std::numeric_limits<double>::denorm_min();
  std::vector<double> v{dmax, dmax, dmax, dmax, sub, sub, sub, 0.0};
  VolumeDesc desc;
  desc.dims = {2, 2, 2};
  desc.type = VoxelType::kF64;
  MemorySource source(desc, testing::to_bytes(v));
  TempDir tmp;
  BuildOptions opt;
  opt.brick_inner = {1, 1, 1};
  ASSERT_TRUE(build_file(source, opt, tmp.file("d.brick")));
  auto r = Reader::open(tmp.file("d.brick"));
  ASSERT_TRUE(r);
  std::vector<std::byte> b(8);
  ASSERT_TRUE(r->read_box(1, Box{{0, 0, 0}, {1, 1, 1}}, b).is_ok());
  const double m = testing::from_bytes<double>(b)[0];
  // (4·DBL_MAX + 3·denorm_min) / 8 = DBL_MAX / 2 (the subnormals vanish in rounding)
  EXPECT_EQ(m, dmax / 2);
}

TEST(RoundTrip, ConstantBricksHaveNoPayload) {
  std::vector<std::uint16_t> v(16 * 16 * 16, 77);
  for (std::size_t i = 0; i < 16 * 16; ++i) v[v.size() - 1 - i] = static_cast<std::uint16_t>(i);
  VolumeDesc desc;
  desc.dims = {16, 16, 16};
  desc.type = VoxelType::kU16;
  MemorySource source(desc, testing::to_bytes(v));
  TempDir tmp;
  BuildOptions opt;
  opt.brick_inner = {8, 8, 8};
  opt.ghost = 0;
  auto rep = build_file(source, opt, tmp.file("c.brick"));
  ASSERT_TRUE(rep);
  auto r = Reader::open(tmp.file("c.brick"));
  ASSERT_TRUE(r);
  const BrickRecord& rec = r->brick(0, {0, 0, 0});
  EXPECT_TRUE(rec.is_constant());
  EXPECT_EQ(rec.stored_bytes, 0u);
  EXPECT_EQ(rec.min[0].as<std::uint16_t>(), 77);
  EXPECT_FALSE(r->brick(0, {0, 0, 1}).is_constant());
  EXPECT_GT(rep->constant_bricks, 0u);
}

TEST(Reader, ConcurrentReadsAgree) {
  const Vec3u dims{48, 40, 33};
  const auto values = make_values<std::uint16_t>(product(dims), 11);
  VolumeDesc desc;
  desc.dims = dims;
  desc.type = VoxelType::kU16;
  MemorySource source(desc, testing::to_bytes(values));
  TempDir tmp;
  BuildOptions opt;
  opt.brick_inner = {16, 16, 16};
  opt.chain.codec = *parse_codec_spec("zstd:1");
  ASSERT_TRUE(build_file(source, opt, tmp.file("m.brick")));
  auto r = Reader::open(tmp.file("m.brick"));
  ASSERT_TRUE(r);
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int iter = 0; iter < 20; ++iter) {
        for (std::size_t k = 0; k < r->level_count(); ++k) {
          const auto& lv = r->level(k);
          const Vec3u pos{std::uint64_t(t + iter) % lv.brick_grid[0], std::uint64_t(iter) % lv.brick_grid[1], 0};
          std::vector<std::byte> a(r->brick_bytes(k, pos, (t & 1) != 0));
          if (!r->read_brick(k, pos, a, (t & 1) != 0).is_ok()) ++failures;
        }
        std::vector<std::byte> all(product(dims) * 2);
        if (!r->read_box(0, Box{{0, 0, 0}, dims}, all).is_ok() || testing::from_bytes<std::uint16_t>(all) != values) {
          ++failures;
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
}

TEST(Build, MemoryBudgetTooSmallIsAClearError) {
  const Vec3u dims{64, 64, 64};
  VolumeDesc desc;
  desc.dims = dims;
  desc.type = VoxelType::kU16;
  MemorySource source(desc, std::vector<std::byte>(product(dims) * 2));
  TempDir tmp;
  BuildOptions opt;
  opt.memory_budget = 1 << 20;
  auto rep = build_file(source, opt, tmp.file("x.brick"));
  ASSERT_FALSE(rep);
  EXPECT_EQ(rep.status().code(), ErrorCode::kOutOfMemory);
  // The library speaks of its option, not of a tool's flag (brick-convert adds "--memory").
  EXPECT_NE(rep.status().message().find("raise the memory budget"), std::string::npos) << rep.status().message();
  EXPECT_EQ(rep.status().message().find("--"), std::string::npos) << rep.status().message();
  EXPECT_FALSE(std::filesystem::exists(tmp.file("x.brick")));
}

TEST(Build, SpillsBeyondTheBudgetAndStaysIdentical) {
  const Vec3u dims{96, 96, 96};
  const auto values = make_values<std::uint16_t>(product(dims), 13);
  VolumeDesc desc;
  desc.dims = dims;
  desc.type = VoxelType::kU16;
  TempDir tmp;
  BuildOptions opt;
  opt.brick_inner = {16, 16, 16};
  opt.chain.codec = *parse_codec_spec("none");
  opt.threads = 2;
  MemorySource a(desc, testing::to_bytes(values));
  ASSERT_TRUE(build_file(a, opt, tmp.file("mem.brick")));
  opt.memory_budget = estimate_build_memory(desc, opt) + (256 << 10);
  MemorySource b(desc, testing::to_bytes(values));
  auto rep = build_file(b, opt, tmp.file("spill.brick"));
  ASSERT_TRUE(rep) << rep.status().message();
  EXPECT_GT(rep->spilled_bytes, 0u);
  auto ra = Reader::open(tmp.file("mem.brick"));
  auto rb = Reader::open(tmp.file("spill.brick"));
  ASSERT_TRUE(ra && rb);
  std::vector<std::byte> x(product(dims) * 2), y(product(dims) * 2);
  ASSERT_TRUE(ra->read_box(0, Box{{0, 0, 0}, dims}, x).is_ok());
  ASSERT_TRUE(rb->read_box(0, Box{{0, 0, 0}, dims}, y).is_ok());
  EXPECT_EQ(x, y);
  EXPECT_EQ(std::filesystem::file_size(tmp.file("mem.brick")), std::filesystem::file_size(tmp.file("spill.brick")));
}

TEST(Build, OutputIsDeterministicAcrossThreadCounts) {
  const Vec3u dims{50, 41, 37};
  const auto values = make_values<float>(product(dims), 17);
  VolumeDesc desc;
  desc.dims = dims;
  desc.type = VoxelType::kF32;
  TempDir tmp;
  BuildOptions opt;
  opt.brick_inner = {16, 16, 16};
  opt.chain.codec = *parse_codec_spec("zstd:3");
  std::vector<std::string> files;
  for (unsigned t : {1u, 2u, 4u}) {
    opt.threads = t;
    MemorySource s(desc, testing::to_bytes(values));
    files.push_back(tmp.file("t" + std::to_string(t) + ".brick"));
    ASSERT_TRUE(build_file(s, opt, files.back()));
  }
  auto slurp = [](const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  EXPECT_EQ(slurp(files[0]), slurp(files[1]));
  EXPECT_EQ(slurp(files[0]), slurp(files[2]));
}

}  // namespace
}  // namespace brickfmt

namespace brickfmt {
namespace {

// Regression: min/max treat -0 and +0 as equal, but the histogram keeps them in
// separate bins; every voxel must be counted exactly once on every level.
TEST(Histogram, SignedZerosAreCountedOnEveryLevel) {
  const Vec3u dims{17, 13, 11};
  std::vector<float> v(product(dims));
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i] = (i % 3 == 0) ? 0.0f : (i % 3 == 1 ? -0.0f : (i % 5 == 0 ? 1.0f : -0.0f));
  VolumeDesc desc;
  desc.dims = dims;
  desc.type = VoxelType::kF32;
  testing::TempDir tmp;
  std::vector<std::vector<std::uint64_t>> first;
  for (unsigned threads : {1u, 2u}) {
    MemorySource src(desc, testing::to_bytes(v));
    BuildOptions opt;
    opt.brick_inner = {4, 4, 4};
    opt.threads = threads;
    ASSERT_TRUE(build_file(src, opt, tmp.file("z.brick")));
    auto r = Reader::open(tmp.file("z.brick"));
    ASSERT_TRUE(r);
    std::vector<std::vector<std::uint64_t>> all;
    for (std::size_t k = 0; k < r->level_count(); ++k) {
      const LevelHistogram& h = r->histogram(k, 0);
      std::uint64_t sum = h.nan_count;
      for (auto c : h.counts) sum += c;
      EXPECT_EQ(sum, product(r->level(k).dims)) << "level " << k << " threads " << threads;
      all.push_back(h.counts);
    }
    if (threads == 1)
      first = all;
    else
      EXPECT_EQ(all, first);
  }
}

}  // namespace
}  // namespace brickfmt
