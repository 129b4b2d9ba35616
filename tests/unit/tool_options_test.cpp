// The command-line pieces the tools share: enum name tables (parse, print and
// the error's list of choices from one table), sizes, the common options, the
// rendering options of brick-view and brick-bench, the camera paths, and
// brick-bench's resolve step (its --quick defaults, and the lossy items and
// budgets it checks before anything is built).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "bench_options.hpp"
#include "camera.hpp"
#include "cli_options.hpp"
#include "enum_names.hpp"
#include "render_cli.hpp"

namespace {

enum class Fruit { kApple, kPear, kPlum };
constexpr brickcli::EnumName<Fruit> kFruitNames[] = {
    {Fruit::kApple, "apple"}, {Fruit::kPear, "pear"}, {Fruit::kPlum, "plum"}};

TEST(ToolOptions, EnumNamesParsePrintAndList) {
  EXPECT_EQ(brickcli::parse_name(kFruitNames, "pear"), Fruit::kPear);
  EXPECT_FALSE(brickcli::parse_name(kFruitNames, "Pear"));  // exact: no case folding
  EXPECT_FALSE(brickcli::parse_name(kFruitNames, ""));
  EXPECT_STREQ(brickcli::name_of(kFruitNames, Fruit::kPlum), "plum");
  EXPECT_STREQ(brickcli::name_of(kFruitNames, static_cast<Fruit>(7)), "?");
  EXPECT_EQ(brickcli::choices_text(kFruitNames), "apple, pear or plum");
  constexpr brickcli::EnumName<Fruit> kTwo[] = {{Fruit::kApple, "a"}, {Fruit::kPear, "b"}};
  EXPECT_EQ(brickcli::choices_text(kTwo), "a or b");
  for (const auto& e : kFruitNames)
    EXPECT_EQ(brickcli::parse_name(kFruitNames, brickcli::name_of(kFruitNames, e.value)), e.value);
}

TEST(ToolOptions, SizeOptionNamesTheOptionAndTheText) {
  EXPECT_EQ(*brickcli::parse_size_option("--pool", "512MiB"), 512ull << 20);
  EXPECT_EQ(*brickcli::parse_size_option("--pool", "4096"), 4096u);
  for (const char* bad : {"0", "", "lots", "-1", "1.5Q"}) {
    const auto r = brickcli::parse_size_option("--cache", bad);
    ASSERT_FALSE(r) << bad;
    EXPECT_EQ(r.status().code(), brickfmt::ErrorCode::kInvalidArgument);
    EXPECT_EQ(r.status().message(), std::string("--cache must be a size like 512MiB, got '") + bad + "'");
  }
}

// Parses `args` (after the program name) into an app described by `describe`.
template <class Describe>
void parse(CLI::App& app, std::vector<std::string> args, Describe&& describe) {
  describe(app);
  std::vector<const char*> argv{"tool"};
  for (const auto& a : args) argv.push_back(a.c_str());
  app.parse(static_cast<int>(argv.size()), argv.data());
}

TEST(ToolOptions, CommonOptionsAndTheirHelp) {
  CLI::App app{"t"};
  brickcli::CommonOptions c;
  parse(app, {"--threads", "3", "-q", "--json", "--memory", "1GiB"},
        [&](CLI::App& a) { brickcli::add_common_options(a, c, {.memory = "memory budget", .quiet = "hush"}); });
  EXPECT_EQ(c.threads, 3u);
  EXPECT_TRUE(c.quiet);
  EXPECT_TRUE(c.json);
  EXPECT_EQ(c.memory, "1GiB");
  const std::string help = app.help();
  EXPECT_NE(help.find("hush"), std::string::npos);
  EXPECT_NE(help.find("worker threads (default: all cores)"), std::string::npos);
  EXPECT_NE(help.find("--version"), std::string::npos);
  // A tool without --memory does not offer it.
  CLI::App bare{"t"};
  brickcli::CommonOptions d;
  EXPECT_THROW(parse(bare, {"--memory", "1GiB"}, [&](CLI::App& a) { brickcli::add_common_options(a, d, {}); }),
               CLI::ParseError);
}

TEST(ToolOptions, RenderSizeIsCheckedWholly) {
  brickview::RenderArgs a;
  auto b = brickview::resolve_render_args(a);
  ASSERT_TRUE(b);
  EXPECT_EQ(b->width, 1920u);
  EXPECT_EQ(b->height, 1080u);
  EXPECT_EQ(b->pool_bytes, 1ull << 30);
  EXPECT_EQ(b->steady_frames, 0u);
  a.size = "640X360";
  EXPECT_EQ(brickview::resolve_render_args(a)->width, 640u);
  EXPECT_EQ(brickview::resolve_render_args(a, {"9x9", 4})->steady_frames, 4u);
  a.size = "8192x8192";  // 64 Mpixels: the limit itself
  EXPECT_TRUE(brickview::resolve_render_args(a));
  for (const char* bad : {"8193x8192", "0x10", "10x0", "16385x1", "96x64junk", "96", "96x", "x64", "-5x3", "96,64"}) {
    a.size = bad;
    const auto r = brickview::resolve_render_args(a);
    ASSERT_FALSE(r) << bad;
    EXPECT_NE(r.status().message().find("--size must be WxH"), std::string::npos);
  }
  a.size.reset();
  a.pool = "0";
  EXPECT_FALSE(brickview::resolve_render_args(a));
}

TEST(ToolOptions, CameraPathsTurnAndZoom) {
  brickview::CameraSpec start;
  start.azimuth_deg = 10;
  start.zoom = 2;
  const auto orbit = brickview::orbit_path(start, 4);
  ASSERT_EQ(orbit.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(orbit[i].azimuth_deg, 10 + 90.0 * i);
    EXPECT_EQ(orbit[i].zoom, 2);
  }
  const auto zoom = brickview::zoom_path(start, 8, 3);
  ASSERT_EQ(zoom.size(), 3u);
  EXPECT_EQ(zoom[0].zoom, 2);  // exactly the start
  EXPECT_DOUBLE_EQ(zoom[1].zoom, 4);
  EXPECT_DOUBLE_EQ(zoom[2].zoom, 8);
  for (const auto& v : zoom) EXPECT_EQ(v.azimuth_deg, 10);
  ASSERT_EQ(brickview::zoom_path(start, 8, 1).size(), 1u);
  EXPECT_EQ(brickview::zoom_path(start, 8, 1)[0].zoom, 2);
}

brickfmt::Result<brickbench::BenchRequest> resolve_bench(std::vector<std::string> args) {
  CLI::App app{"t"};
  brickbench::BenchArgs a;
  parse(app, args, [&](CLI::App& x) { brickbench::add_bench_options(x, a); });
  return brickbench::resolve_request(a);
}

TEST(ToolOptions, BenchQuickDefaultsApplyWhereNotGiven) {
  auto full = resolve_bench({"in.nrrd"});
  ASSERT_TRUE(full) << full.status().message();
  EXPECT_EQ(full->lists.bricks, (std::vector<std::uint32_t>{16, 32, 64, 128, 256}));
  EXPECT_EQ(full->render.width, 1920u);
  EXPECT_EQ(full->views, 8u);
  EXPECT_EQ(full->render.steady_frames, 3u);
  auto quick = resolve_bench({"in.nrrd", "--quick", "--brick", "16", "--views", "2"});
  ASSERT_TRUE(quick) << quick.status().message();
  EXPECT_EQ(quick->lists.bricks, (std::vector<std::uint32_t>{16}));  // given: kept
  EXPECT_EQ(quick->views, 2u);
  EXPECT_EQ(quick->zoom_views, brickbench::kQuickRun.zoom_views);
  EXPECT_EQ(quick->render.width, 640u);
  EXPECT_EQ(quick->render.steady_frames, brickbench::kQuickRun.steady_frames);
  EXPECT_EQ(quick->lossy, brickbench::kQuickRun.lossy);
  EXPECT_EQ(quick->rates, (std::vector<double>{1, 2}));
}

TEST(ToolOptions, BenchChecksLossyItemsAndBudgetsBeforeBuilding) {
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"in.nrrd", "--lossy", "zfp:0"},
                                              {"in.nrrd", "--lossy", "gzip:9"},
                                              {"in.nrrd", "--size-budget", "lots"},
                                              {"in.nrrd", "--time-budget", "0x"},
                                              {"in.nrrd", "--rate", "0"},
                                              {"in.nrrd", "--lod-bias", ""},
                                              {"in.nrrd", "--views", "0"},
                                              {"in.nrrd", "--memory", "0"},
                                              {"in.nrrd", "--dims", "1,2"},
                                              {}}) {
    const auto r = resolve_bench(bad);
    ASSERT_FALSE(r) << (bad.size() > 1 ? bad[1] + " " + bad[2] : "no input");
    EXPECT_EQ(r.status().code(), brickfmt::ErrorCode::kInvalidArgument);
  }
  EXPECT_TRUE(resolve_bench({"in.nrrd", "--lossy", "none", "--size-budget", "200MiB", "--time-budget", "40ms"}));
  const auto m = resolve_bench({"in.nrrd", "--memory", "256MiB", "--threads", "2"});
  ASSERT_TRUE(m);
  EXPECT_EQ(m->build.memory_budget, 256ull << 20);
  EXPECT_EQ(m->build.threads, 2u);
  EXPECT_EQ(m->input.import.threads, 2u);
}

TEST(ToolOptions, BenchBudgetsResolveAgainstTheResults) {
  brickbench::BenchOutputs out;
  auto b = brickbench::resolve_budgets(out, 1000, 20);
  ASSERT_TRUE(b);
  EXPECT_DOUBLE_EQ(b->first, 1250);
  EXPECT_DOUBLE_EQ(b->second, 25);
  out.size_budget = "1KiB";
  out.time_budget = "40ms";
  b = brickbench::resolve_budgets(out, 1000, 20);
  ASSERT_TRUE(b);
  EXPECT_DOUBLE_EQ(b->first, 1024);
  EXPECT_DOUBLE_EQ(b->second, 40);
}

}  // namespace
