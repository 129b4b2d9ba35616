// brick-bench's command line: described (the options as typed, with the
// sweep's defaults and --quick's in one table each), then resolved into a
// complete request with every option checked — lists, lossy items and budgets
// included — before anything is built.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bench_build.hpp"
#include "bench_render.hpp"
#include "bench_sweep.hpp"
#include "brickfmt/builder.hpp"
#include "cli_options.hpp"
#include "render_cli.hpp"

namespace brickbench {

// What a run sweeps when an option is not given: the full run's, or --quick's.
struct BenchDefaults {
  const char *bricks, *codecs, *ghosts, *lossy, *lod_bias, *rates, *size;
  std::uint32_t views, zoom_views, steady_frames;
};
inline constexpr BenchDefaults kFullRun{"16,32,64,128,256",
                                        "none,lz4,zstd:1,zstd:9,bzip2:9",
                                        "0,1,2",
                                        "zfp:1e-4,zfp:1e-3,zfp:1e-2,quantize:16,quantize:8",
                                        "0,0.5,1,2",
                                        "0.5,1,2",
                                        "1920x1080",
                                        8,
                                        5,
                                        3};
inline constexpr BenchDefaults kQuickRun{
    "32,64,128", "lz4,zstd:1", "1", "zfp:1e-3,quantize:8", "0,1", "1,2", "640x360", 3, 3, 2};

// The importer options brick-bench passes on (a subset of brick-convert's).
struct BenchImportArgs {
  std::string dims, type, spacing, series, variable, dataset;
};

// Where the results and the temporary files go, and the recommendation's budgets
// (checked at resolve; they resolve against the results).
struct BenchOutputs {
  std::string work, csv, plots;
  bool keep = false;
  std::string size_budget = "1.25x", time_budget = "1.25x";
};

// The command line as given; nullopt: not given (the run's default applies).
struct BenchArgs {
  std::string input;
  std::optional<std::string> bricks, codecs, ghosts, lossy, lod_bias, rates;
  std::string layouts = "hilbert";
  std::optional<std::uint32_t> views, zoom_views;
  brickview::RenderArgs render;
  bool full_grid = false, quick = false;
  BenchOutputs out;
  BenchImportArgs import;
  brickcli::CommonOptions common;
};

void add_bench_options(CLI::App& app, BenchArgs& args);
// The help's closing notes: what is swept and measured, --quick's settings.
std::string bench_help_footer();

struct BenchRequest {
  InputSpec input;
  SweepLists lists;
  std::string lossy;  // checked; "" or "none": no lossy settings
  std::vector<double> lod_biases, rates;
  RenderConfig render;
  std::uint32_t views = 0, zoom_views = 0;
  brickfmt::BuildOptions build;  // what every build shares (threads, memory budget)
  BenchOutputs out;
  brickcli::CommonOptions common;
};

// Errors: kInvalidArgument naming the option and the bad item.
brickfmt::Result<BenchRequest> resolve_request(const BenchArgs& args);

// --size-budget (bytes) and --time-budget (ms), "Nx" against the smallest file and
// the fastest render measured. Errors: kInvalidArgument.
brickfmt::Result<std::pair<double, double>> resolve_budgets(const BenchOutputs& out, double smallest_bytes,
                                                            double fastest_ms);

}  // namespace brickbench
