// The synthetic volumes: exact ramp values, determinism across slab sizes and
// thread counts, the shapes of sphere, Mandelbulb and CT phantom, huge
// volumes in O(slab) memory, and spec parsing errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>

#include "fixtures_util.hpp"
#include "importers/importers.hpp"
#include "importers/synthetic_fields.hpp"

namespace {

using brickfmt::ErrorCode;
using brickfmt::VoxelType;
using namespace brickfmt_test;

auto opener(const std::string& spec, std::uint32_t threads = 0) {
  return [spec, threads] {
    brickconv::ImportOptions o;
    o.threads = threads;
    return brickconv::open_synthetic(brickconv::disk_files(), spec, o);
  };
}

template <class T>
std::vector<T> read_all_as(const std::string& spec) {
  auto in = brickconv::open_synthetic(brickconv::disk_files(), spec, {});
  EXPECT_TRUE(in.is_ok()) << in.status().message();
  if (!in.is_ok()) return {};
  auto bytes = read_volume(**in, 1 << 20);
  EXPECT_TRUE(bytes.is_ok());
  std::vector<T> v(bytes->size() / sizeof(T));
  std::memcpy(v.data(), bytes->data(), bytes->size());
  return v;
}

TEST(ImporterSynthetic, RampIsExactAndWraps) {
  const auto i64 = read_all_as<std::int64_t>("synth:ramp:7x5x3:i64");
  ASSERT_EQ(i64.size(), 105u);
  for (std::size_t i = 0; i < i64.size(); ++i) EXPECT_EQ(i64[i], static_cast<std::int64_t>(i));
  const auto u8 = read_all_as<std::uint8_t>("synth:ramp:300x1x2:u8");
  for (std::size_t i = 0; i < u8.size(); ++i) EXPECT_EQ(u8[i], static_cast<std::uint8_t>(i % 256));
  const auto i8 = read_all_as<std::int8_t>("synth:ramp:200x1x1:i8");
  EXPECT_EQ(i8[127], 127);
  EXPECT_EQ(i8[128], -128);
  const auto slice = read_all_as<std::uint16_t>("synth:ramp:7x5x1");
  ASSERT_EQ(slice.size(), 35u);
  EXPECT_EQ(slice[34], 34);
  const auto f32 = read_all_as<float>("synth:ramp:7x5x3:f32");
  EXPECT_EQ(f32[104], 104.0f);
  auto in = brickconv::open_synthetic(brickconv::disk_files(), "synth:ramp:7x5x3", {});
  ASSERT_TRUE(in.is_ok());
  EXPECT_EQ((*in)->describe().type, VoxelType::kU16);  // the default TYPE
  EXPECT_EQ(meta((*in)->describe(), "source_format"), "synthetic");
  EXPECT_EQ(meta((*in)->describe(), "synthetic.generator"), "ramp");
}

TEST(ImporterSynthetic, EveryGeneratorAndTypeIsDeterministicAcrossSlabsAndThreads) {
  for (const char* name : {"ramp", "noise", "sphere", "mandelbulb", "ct"}) {
    for (const char* type : {"u8", "i8", "u16", "i16", "u32", "i32", "u64", "i64", "f32", "f64"}) {
      const std::string spec = std::string("synth:") + name + ":9x7x5:" + type;
      SCOPED_TRACE(spec);
      auto reference = opener(spec, 1)();
      ASSERT_TRUE(reference.is_ok()) << reference.status().message();
      auto expected = read_volume(**reference, 5);
      ASSERT_TRUE(expected.is_ok());
      expect_volume(opener(spec, 1), *expected);
      expect_volume(opener(spec, 4), *expected);
    }
  }
}

TEST(ImporterSynthetic, ShapesLookLikeTheirNames) {
  const auto sphere = read_all_as<std::uint16_t>("synth:sphere:21x21x21:u16");
  EXPECT_EQ(sphere[(10 * 21 + 10) * 21 + 10], 65535);  // the centre voxel sits at the centre
  EXPECT_EQ(sphere[0], 0);                             // corners lie outside
  EXPECT_LT(sphere[(10 * 21 + 10) * 21 + 15], sphere[(10 * 21 + 10) * 21 + 12]);

  const auto bulb = read_all_as<std::uint8_t>("synth:mandelbulb:48x48x48:u8");
  std::size_t empty = 0, inside = 0;
  std::set<std::uint8_t> levels;
  for (auto v : bulb) {
    empty += v == 0;
    inside += v == 255;
    levels.insert(v);
  }
  EXPECT_GT(empty, bulb.size() / 4) << "a Mandelbulb volume is mostly empty space";
  EXPECT_GT(inside, bulb.size() / 50);
  EXPECT_GT(levels.size(), 30u) << "the escape-time shell has structure";
  EXPECT_EQ(brickconv::detail::mandelbulb_value(0, 0, 0), 1.0);
  EXPECT_EQ(brickconv::detail::mandelbulb_value(1.2, 1.2, 1.2), 0.0);

  const auto ct = read_all_as<std::int16_t>("synth:ct:64x64x8:i16");
  int padding = 0, air = 0, soft = 0, lung = 0, bone = 0;
  for (auto v : ct) {
    padding += v == -1024;
    air += v > -1030 && v < -970;
    soft += v > -150 && v < 150;
    lung += v > -900 && v < -800;
    bone += v > 600;
  }
  EXPECT_GT(padding, 0);
  EXPECT_GT(air, 0);
  EXPECT_GT(soft, static_cast<int>(ct.size() / 5));
  EXPECT_GT(lung, static_cast<int>(ct.size() / 50));
  EXPECT_GT(bone, 0);
  auto u16 = brickconv::open_synthetic(brickconv::disk_files(), "synth:ct:8x8x8:u16", {});
  ASSERT_TRUE(u16.is_ok());
  EXPECT_EQ(meta((*u16)->describe(), "rescale_intercept"), "-1024");

  const auto noise = read_all_as<std::uint8_t>("synth:noise:64x64x4:u8");
  std::vector<int> histogram(256);
  for (auto v : noise) ++histogram[v];
  for (int h : histogram) EXPECT_NEAR(h, 64, 40);
}

TEST(ImporterSynthetic, HugeVolumesNeedOnlySlabMemory) {
  auto in = brickconv::open_synthetic(brickconv::disk_files(), "synth:ramp:2048x2048x2048:u64", {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().dims, (brickfmt::Vec3u{2048, 2048, 2048}));
  std::vector<std::byte> slice(2048ull * 2048 * 8);
  ASSERT_TRUE((*in)->read_slab(2047, 1, slice).is_ok());
  std::uint64_t last;
  std::memcpy(&last, slice.data() + slice.size() - 8, 8);
  EXPECT_EQ(last, 2048ull * 2048 * 2048 - 1);
  auto bulb = brickconv::open_synthetic(brickconv::disk_files(), "synth:mandelbulb:2048x2048x2048:u16", {});
  ASSERT_TRUE(bulb.is_ok());
}

// Extents are the format's own limit (brickfmt::kMaxAxisExtent, 2^40), not
// a stricter one of the importers (they used to stop at 2^31).
TEST(ImporterSynthetic, AnAxisUpToTheFormatsLimitIsAVolume) {
  auto line = brickconv::open_synthetic(brickconv::disk_files(), "synth:ramp:3000000000x1x1:u8", {});
  ASSERT_TRUE(line.is_ok()) << line.status().message();
  EXPECT_EQ((*line)->describe().dims, (brickfmt::Vec3u{3000000000, 1, 1}));
  auto longest = brickconv::open_synthetic(brickconv::disk_files(), "synth:ramp:1x1x1099511627776:u8", {});
  ASSERT_TRUE(longest.is_ok()) << longest.status().message();
  std::vector<std::byte> last(1);
  ASSERT_TRUE((*longest)->read_slab(1099511627775ull, 1, last).is_ok());
  EXPECT_EQ(last[0], std::byte{0xff});  // the ramp's index 2^40 - 1, low byte
  auto beyond = brickconv::open_synthetic(brickconv::disk_files(), "synth:ramp:1x1x1099511627777:u8", {});
  ASSERT_FALSE(beyond.is_ok());
  EXPECT_NE(beyond.status().message().find("every extent must be 1..1099511627776"), std::string::npos)
      << beyond.status().message();
}

TEST(ImporterSynthetic, BadSpecsAreInvalidArguments) {
  for (const char* spec : {"synth:", "synth:torus:4x4x4", "synth:ramp:4x4", "synth:ramp:4x4x0", "synth:ramp:4xx4",
                           "synth:ramp:4x4x4:u12", "synth:ramp:4x4x4:u8:extra", "synth:ramp:2000000000000x1x1",
                           "synth:ramp:2000000000x2000000000x2000000000", "ramp:4x4x4"}) {
    SCOPED_TRACE(spec);
    auto in = brickconv::open_synthetic(brickconv::disk_files(), spec, {});
    ASSERT_FALSE(in.is_ok());
    EXPECT_EQ(in.status().code(), ErrorCode::kInvalidArgument) << in.status().message();
  }
  brickconv::ImportOptions o;
  o.type = VoxelType::kF32;
  auto in = brickconv::open_synthetic(brickconv::disk_files(), "synth:sphere:4x4x4", o);
  ASSERT_TRUE(in.is_ok());
  EXPECT_EQ((*in)->describe().type, VoxelType::kF32);
  EXPECT_EQ(brickconv::open_synthetic(brickconv::disk_files(), "synth:sphere:4x4x4:u8", o).status().code(),
            ErrorCode::kInvalidArgument);
  o = {};
  o.spacing = brickfmt::Vec3d{0.5, 0.5, 2};
  in = brickconv::open_volume("synth:sphere:4x4x4", "", o);
  ASSERT_TRUE(in.is_ok());
  EXPECT_EQ((*in)->describe().spacing, (brickfmt::Vec3d{0.5, 0.5, 2}));
}

}  // namespace
