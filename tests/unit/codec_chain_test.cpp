// The codec chain and the build options as values: describe, resolve (defaults filled,
// everything checked once), and the library's own defaults — the ones brick-convert has.
#include <gtest/gtest.h>

#include <thread>

#include "brickfmt/builder.hpp"
#include "brickfmt/codec.hpp"

namespace {

using namespace brickfmt;

VolumeDesc volume(VoxelType type, Vec3u dims = {100, 90, 80}) {
  VolumeDesc d;
  d.dims = dims;
  d.type = type;
  return d;
}

TEST(CodecChain, DefaultIsShuffleAutoThenLz4) {
  const CodecChain c;
  EXPECT_EQ(c.codec.id, CodecId::kLz4);
  EXPECT_EQ(c.shuffle(), ShuffleMode::kAuto);
  EXPECT_EQ(c.quantize_bits(), 0u);
  EXPECT_FALSE(c.lossy());
  auto r = resolve_codec_chain(c, VoxelType::kU16);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_EQ(r->codec.level, 1);  // lz4's only level
  ASSERT_EQ(r->filters.size(), 1u);
  EXPECT_EQ(std::get<ShuffleFilter>(r->filters[0]).mode, ShuffleMode::kAuto);
}

TEST(CodecChain, ResolveFillsLevelsAndPutsFiltersInTheFormatsOrder) {
  CodecChain c;
  c.codec = CodecSpec{CodecId::kZstd, 0};
  c.filters = {QuantizeFilter{8}};  // no shuffle filter: off
  auto r = resolve_codec_chain(c, VoxelType::kF32);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_EQ(r->codec.level, 3);
  ASSERT_EQ(r->filters.size(), 2u);
  EXPECT_EQ(std::get<QuantizeFilter>(r->filters[0]).bits, 8u);
  EXPECT_EQ(std::get<ShuffleFilter>(r->filters[1]).mode, ShuffleMode::kOff);
  EXPECT_TRUE(r->lossy());
  auto again = resolve_codec_chain(*r, VoxelType::kF32);
  ASSERT_TRUE(again);
  EXPECT_EQ(*again, *r);  // resolving a resolved chain changes nothing
  EXPECT_EQ(make_codec_chain(CodecSpec{CodecId::kZstd, 3}, ShuffleMode::kOff, 8), *r);
}

TEST(CodecChain, ResolveRefusesWhatTheFormatCannotRecord) {
  auto message = [](const CodecChain& c, VoxelType t) {
    auto r = resolve_codec_chain(c, t);
    EXPECT_FALSE(r);
    if (r) return std::string();
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
    return r.status().message();
  };
  CodecChain twice;
  twice.filters = {ShuffleFilter{}, ShuffleFilter{ShuffleMode::kOn}};
  EXPECT_NE(message(twice, VoxelType::kU16).find("once"), std::string::npos);
  CodecChain order;
  order.filters = {ShuffleFilter{}, QuantizeFilter{8}};
  EXPECT_NE(message(order, VoxelType::kF32).find("before shuffle"), std::string::npos);
  EXPECT_NE(message(make_codec_chain({}, ShuffleMode::kAuto, 12), VoxelType::kF32).find("8 or 16"), std::string::npos);
  const CodecChain zfp = make_codec_chain(CodecSpec{CodecId::kZfp, 0, 1e-3});
  EXPECT_NE(message(zfp, VoxelType::kI16).find("use a lossless codec"), std::string::npos);
  EXPECT_NE(message(make_codec_chain({}, ShuffleMode::kAuto, 8), VoxelType::kU8).find("float32/float64 data only"),
            std::string::npos);
  EXPECT_NE(message(make_codec_chain(CodecSpec{CodecId::kZfp, 0, 1e-3}, ShuffleMode::kAuto, 8), VoxelType::kF32)
                .find("do not combine"),
            std::string::npos);
  EXPECT_NE(message(make_codec_chain(CodecSpec{CodecId::kZfp, 0, 0.0}), VoxelType::kF32).find("accuracy"),
            std::string::npos);
  EXPECT_NE(message(make_codec_chain(CodecSpec{CodecId::kZstd, 40}), VoxelType::kU16).find("out of range"),
            std::string::npos);
  EXPECT_NE(message(make_codec_chain(CodecSpec{static_cast<CodecId>(9), 0}), VoxelType::kU16).find("unknown"),
            std::string::npos);
}

TEST(CodecChain, ShuffleModesByName) {
  for (ShuffleMode m : {ShuffleMode::kAuto, ShuffleMode::kOn, ShuffleMode::kOff}) {
    EXPECT_EQ(parse_shuffle_mode(shuffle_mode_name(m)), m);
  }
  EXPECT_EQ(parse_shuffle_mode("auto"), ShuffleMode::kAuto);
  EXPECT_FALSE(parse_shuffle_mode("On"));
  EXPECT_FALSE(parse_shuffle_mode(""));
}

TEST(BuildOptionsResolve, FillsEveryDefault) {
  const BuildOptions o;
  auto r = resolve_build_options(volume(VoxelType::kU16), o);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_EQ(r->chain, *resolve_codec_chain(o.chain, VoxelType::kU16));
  EXPECT_EQ(r->memory_budget, default_memory_budget());
  EXPECT_EQ(r->threads, std::max(1u, std::thread::hardware_concurrency()));
  ASSERT_TRUE(r->sub_brick_stats);
  // The library's rule for 64^3 bricks: one 32^3 table with the file's ghost.
  EXPECT_EQ(*r->sub_brick_stats, (std::vector<SubBrickShape>{{{32, 32, 32}, 1}}));
  auto again = resolve_build_options(volume(VoxelType::kU16), *r);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->chain, r->chain);
  EXPECT_EQ(again->sub_brick_stats, r->sub_brick_stats);
  EXPECT_EQ(again->memory_budget, r->memory_budget);
  EXPECT_EQ(again->threads, r->threads);
}

TEST(BuildOptionsResolve, SubBrickRule) {
  auto tables = [](Vec3u inner, std::uint32_t ghost, CodecChain chain, VoxelType t) {
    BuildOptions o;
    o.brick_inner = inner;
    o.ghost = ghost;
    o.chain = chain;
    auto r = resolve_build_options(volume(t), o);
    EXPECT_TRUE(r) << r.status().message();
    return r ? *r->sub_brick_stats : std::vector<SubBrickShape>{};
  };
  EXPECT_EQ(tables({64, 16, 16}, 2, {}, VoxelType::kU8), (std::vector<SubBrickShape>{{{32, 16, 16}, 2}}));
  EXPECT_TRUE(tables({32, 32, 32}, 1, {}, VoxelType::kU8).empty()) << "no table of the stored size";
  EXPECT_TRUE(tables({16, 16, 8}, 1, {}, VoxelType::kU8).empty());
  EXPECT_TRUE(tables({64, 64, 64}, 1, make_codec_chain(CodecSpec{CodecId::kZfp, 0, 1e-3}), VoxelType::kF32).empty())
      << "lossy files have none";
  EXPECT_TRUE(tables({64, 64, 64}, 1, make_codec_chain({}, ShuffleMode::kAuto, 16), VoxelType::kF64).empty());

  BuildOptions listed;
  listed.sub_brick_stats = std::vector<SubBrickShape>{{{16, 16, 16}, 1}, {{8, 8, 8}, 0}, {{16, 16, 16}, 1}};
  auto r = resolve_build_options(volume(VoxelType::kU8), listed);
  ASSERT_TRUE(r);
  EXPECT_EQ(*r->sub_brick_stats, (std::vector<SubBrickShape>{{{16, 16, 16}, 1}, {{8, 8, 8}, 0}}));
  BuildOptions none;
  none.sub_brick_stats.emplace();
  r = resolve_build_options(volume(VoxelType::kU8), none);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->sub_brick_stats->empty());

  BuildOptions too_big;
  too_big.brick_inner = {16, 16, 16};
  too_big.sub_brick_stats = std::vector<SubBrickShape>{{{32, 32, 32}, 1}};
  EXPECT_FALSE(resolve_build_options(volume(VoxelType::kU8), too_big));
  BuildOptions lossy_listed;
  lossy_listed.chain = make_codec_chain({}, ShuffleMode::kAuto, 8);
  lossy_listed.sub_brick_stats = std::vector<SubBrickShape>{{{16, 16, 16}, 1}};
  auto refused = resolve_build_options(volume(VoxelType::kF32), lossy_listed);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.status().message().find("not available for lossy files"), std::string::npos);
}

TEST(BuildOptionsResolve, ChecksTheVolumeOnce) {
  BuildOptions o;
  EXPECT_FALSE(resolve_build_options(volume(VoxelType::kU8, {0, 4, 4}), o));
  VolumeDesc five = volume(VoxelType::kU8);
  five.components = 5;
  EXPECT_FALSE(resolve_build_options(five, o));
  o.ghost = 5;
  EXPECT_FALSE(resolve_build_options(volume(VoxelType::kU8), o));
  BuildOptions lossy_int;
  lossy_int.chain.codec = CodecSpec{CodecId::kZfp, 0, 1e-3};
  auto r = resolve_build_options(volume(VoxelType::kU16), lossy_int);
  ASSERT_FALSE(r);
  EXPECT_NE(r.status().message().find("use a lossless codec"), std::string::npos);
  EXPECT_EQ(estimate_build_memory(volume(VoxelType::kU16), lossy_int), 0u);
  EXPECT_GT(estimate_build_memory(volume(VoxelType::kU16), BuildOptions{}), 0u);
}

}  // namespace
