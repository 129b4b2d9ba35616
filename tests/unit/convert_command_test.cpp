// brick-convert's parse step: a command line becomes a ConvertCommand, and what the command
// line leaves out is the library's default — a program linking the library and brick-convert
// convert the same way.
#include <gtest/gtest.h>

#include <string>
#include <variant>
#include <vector>

#include "convert_command.hpp"

namespace {

using namespace brickfmt;

std::variant<brickconv::ConvertCommand, int> parse(std::vector<std::string> args) {
  args.insert(args.begin(), "brick-convert");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return brickconv::parse_convert_command(static_cast<int>(argv.size()), argv.data());
}

TEST(ConvertCommand, DefaultsAreTheLibrarysDefaults) {
  auto parsed = parse({"in.raw", "-o", "out.brick"});
  ASSERT_TRUE(std::holds_alternative<brickconv::ConvertCommand>(parsed));
  const auto& c = std::get<brickconv::ConvertCommand>(parsed);
  const BuildOptions library;
  EXPECT_EQ(c.input, "in.raw");
  EXPECT_EQ(c.output, "out.brick");
  EXPECT_EQ(c.build.brick_inner, library.brick_inner);
  EXPECT_EQ(c.build.ghost, library.ghost);
  // The same chain once resolved (the command line spells lz4's level out, the default leaves it 0).
  EXPECT_EQ(*resolve_codec_chain(c.build.chain, VoxelType::kU16), *resolve_codec_chain(library.chain, VoxelType::kU16));
  EXPECT_EQ(c.build.layout, library.layout);
  EXPECT_EQ(c.build.layout_seed, library.layout_seed);
  EXPECT_EQ(c.build.downsample, library.downsample);
  EXPECT_EQ(c.build.sub_brick_stats, library.sub_brick_stats);  // unset: the library's rule
  EXPECT_EQ(c.build.memory_budget, library.memory_budget);
  EXPECT_EQ(c.build.threads, library.threads);
  EXPECT_EQ(c.build.fsync, library.fsync);
  EXPECT_EQ(c.settings, "brick=64 ghost=1 codec=lz4 shuffle=auto layout=hilbert filter=mean");
}

TEST(ConvertCommand, OptionsBecomeOneChainAndExplicitTables) {
  auto parsed = parse({"a.h5", "-o", "b.brick", "--codec", "zstd:3", "--shuffle", "on", "--quantize", "8", "--filter",
                       "max", "--sub-brick-stats", "16:2,8", "--brick", "32,32,16", "--memory", "64MiB"});
  ASSERT_TRUE(std::holds_alternative<brickconv::ConvertCommand>(parsed));
  const auto& c = std::get<brickconv::ConvertCommand>(parsed);
  EXPECT_EQ(c.build.chain, make_codec_chain(CodecSpec{CodecId::kZstd, 3}, ShuffleMode::kOn, 8));
  EXPECT_EQ(c.build.downsample, DownsampleFilter::kMax);
  EXPECT_EQ(c.build.brick_inner, (Vec3u{32, 32, 16}));
  EXPECT_EQ(c.build.memory_budget, 64u << 20);
  ASSERT_TRUE(c.build.sub_brick_stats);
  EXPECT_EQ(*c.build.sub_brick_stats, (std::vector<SubBrickShape>{{{16, 16, 16}, 2}, {{8, 8, 8}, 1}}));
  EXPECT_EQ(c.settings, "brick=32,32,16 ghost=1 codec=zstd:3 shuffle=on layout=hilbert filter=max quantize=8");

  auto none = parse({"a.raw", "-o", "b.brick", "--sub-brick-stats", "none"});
  ASSERT_TRUE(std::holds_alternative<brickconv::ConvertCommand>(none));
  const auto& n = std::get<brickconv::ConvertCommand>(none).build.sub_brick_stats;
  ASSERT_TRUE(n);
  EXPECT_TRUE(n->empty());
}

TEST(ConvertCommand, BadValuesStopWithTheUsageCode) {
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"a", "-o", "b", "--shuffle", "sideways"},
                                              {"a", "-o", "b", "--filter", "average"},
                                              {"a", "-o", "b", "--codec", "zstd:99"},
                                              {"a", "-o", "b", "--brick", "1,2"},
                                              {"a", "-o", "b", "--sub-brick-stats", "16:x"},
                                              {"a"}}) {
    auto parsed = parse(bad);
    ASSERT_TRUE(std::holds_alternative<int>(parsed)) << bad.back();
    EXPECT_EQ(std::get<int>(parsed), 2) << bad.back();
  }
  auto help = parse({"--help"});
  ASSERT_TRUE(std::holds_alternative<int>(help));
  EXPECT_EQ(std::get<int>(help), 0);
}

}  // namespace
