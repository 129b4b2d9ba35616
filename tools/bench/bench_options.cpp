#include "bench_options.hpp"

#include <cmath>
#include <cstdlib>

#include "bench_metrics.hpp"
#include "cli_common.hpp"

namespace brickbench {
namespace {

using brickfmt::invalid_argument;
using brickfmt::Status;

std::string with_default(const std::string& help, const char* value) { return help + " (default " + value + ")"; }

void add_sweep_options(CLI::App& app, BenchArgs& a) {
  app.add_option("--brick", a.bricks, with_default("inner brick sizes, cubic", kFullRun.bricks));
  app.add_option("--codec", a.codecs, with_default("lossless codecs", kFullRun.codecs));
  app.add_option("--ghost", a.ghosts, with_default("ghost widths 0..4", kFullRun.ghosts));
  app.add_option("--layout", a.layouts, "brick orders on disk: scanline, morton, hilbert, random (default hilbert)");
  app.add_flag("--full-grid", a.full_grid, "every combination instead of one list at a time");
  app.add_option(
      "--lossy", a.lossy,
      with_default("lossy settings for float data: zfp:R (R x range), quantize:8|16; 'none' to skip", kFullRun.lossy));
  app.add_option("--lod-bias", a.lod_bias, with_default("level-of-detail biases", kFullRun.lod_bias));
  app.add_option("--rate", a.rates, with_default("sampling rates, samples per voxel", kFullRun.rates));
}

void add_render_run_options(CLI::App& app, BenchArgs& a) {
  add_render_options(app, a.render, {kFullRun.size, kFullRun.steady_frames});
  app.add_option("--views", a.views, "views of the rotation (default " + std::to_string(kFullRun.views) + ")");
  app.add_option("--zoom-views", a.zoom_views,
                 "views of the zoom-in (default " + std::to_string(kFullRun.zoom_views) + ")");
  app.add_flag("--quick", a.quick, "a small, fast run (see below)");
}

void add_output_options(CLI::App& app, BenchOutputs& a) {
  app.add_option("--work", a.work, "directory for the temporary files (default: a new one in $TMPDIR or /tmp)");
  app.add_flag("--keep", a.keep, "keep the built files in --work");
  app.add_option("--csv", a.csv, "write one row per setting to this CSV file");
  app.add_option("--plots", a.plots, "write one PNG line chart per trade into this directory");
  app.add_option("--size-budget", a.size_budget,
                 "file size budget for the recommendation: SIZE or Nx the smallest (1.25x)");
  app.add_option("--time-budget", a.time_budget, "render time budget: MS or Nx the fastest (1.25x)");
}

void add_import_options(CLI::App& app, BenchImportArgs& a) {
  app.add_option("--dims", a.dims, "raw input: X,Y,Z");
  app.add_option("--type", a.type, "raw input: voxel type (u8 ... f64)");
  app.add_option("--spacing", a.spacing, "override the input's spacing X,Y,Z");
  app.add_option("--series", a.series, "DICOM series (UID or number)");
  app.add_option("--variable", a.variable, "netCDF variable");
  app.add_option("--dataset", a.dataset, "HDF5 dataset");
}

// A comma list of finite numbers; nullopt when empty or malformed.
std::optional<std::vector<double>> parse_doubles(const std::string& text) {
  std::vector<double> out;
  for (const std::string& s : split_list(text)) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (*end != '\0' || !std::isfinite(v)) return std::nullopt;
    out.push_back(v);
  }
  if (out.empty()) return std::nullopt;
  return out;
}

Status resolve_trades(const BenchArgs& a, const BenchDefaults& d, BenchRequest* q) {
  const std::string biases = a.lod_bias.value_or(d.lod_bias), rates = a.rates.value_or(d.rates);
  const auto b = parse_doubles(biases);
  if (!b) return invalid_argument("--lod-bias must be a list of numbers, got '" + biases + "'");
  const auto r = parse_doubles(rates);
  if (!r) return invalid_argument("--rate must be a list of numbers, got '" + rates + "'");
  for (double v : *r)
    if (!(v > 0 && v <= 64)) return invalid_argument("--rate values must be in (0, 64]");
  q->lod_biases = *b;
  q->rates = *r;
  return Status::ok();
}

Status resolve_render(const BenchArgs& a, const BenchDefaults& d, BenchRequest* q) {
  BRICKFMT_ASSIGN_OR_RETURN(const brickview::RenderBasics b,
                            brickview::resolve_render_args(a.render, {d.size, d.steady_frames}));
  q->views = a.views.value_or(d.views);
  q->zoom_views = a.zoom_views.value_or(d.zoom_views);
  if (q->views == 0 || q->zoom_views == 0 || b.steady_frames == 0)
    return invalid_argument("--views, --zoom-views and --steady-frames must be at least 1");
  q->render.width = b.width;
  q->render.height = b.height;
  q->render.tf = b.tf;
  q->render.pool_bytes = b.pool_bytes;
  q->render.steady_frames = b.steady_frames;
  return Status::ok();
}

// What every build of the sweep shares; the sweep sets the rest (bench_sweep).
brickfmt::Result<brickfmt::BuildOptions> common_build_options(const brickcli::CommonOptions& c) {
  brickfmt::BuildOptions o;
  o.threads = c.threads;
  if (!c.memory.empty()) {
    BRICKFMT_ASSIGN_OR_RETURN(o.memory_budget, brickcli::parse_size_option("--memory", c.memory));
  }
  return o;
}

brickfmt::Result<InputSpec> resolve_input(const std::string& path, const BenchImportArgs& a, unsigned threads) {
  InputSpec in;
  in.path = path;
  in.is_brick = is_brick_file(path);
  in.import.threads = threads;
  if (!a.dims.empty()) {
    in.import.dims = brickcli::parse_vec3u(a.dims, false);
    if (!in.import.dims) return invalid_argument("--dims must be X,Y,Z");
  }
  if (!a.type.empty()) {
    in.import.type = brickfmt::parse_voxel_type(a.type);
    if (!in.import.type) return invalid_argument("--type: unknown voxel type '" + a.type + "'");
  }
  if (!a.spacing.empty()) {
    in.import.spacing = brickcli::parse_vec3d(a.spacing, true);
    if (!in.import.spacing) return invalid_argument("--spacing must be X,Y,Z");
  }
  if (!a.variable.empty()) in.import.variable = a.variable;
  if (!a.dataset.empty()) in.import.dataset = a.dataset;
  in.import.series = a.series;
  return in;
}

// The lossy items' and the budgets' syntax (their values need the data and the results).
Status check_deferred(const BenchRequest& q) {
  if (!q.lossy.empty() && q.lossy != "none") BRICKFMT_RETURN_IF_ERROR(lossy_settings(q.lossy, Setting{}, 1).status());
  return resolve_budgets(q.out, 0, 0).status();
}

}  // namespace

brickfmt::Result<std::pair<double, double>> resolve_budgets(const BenchOutputs& out, double smallest_bytes,
                                                            double fastest_ms) {
  const auto size = parse_budget(out.size_budget, smallest_bytes, true);
  if (!size)
    return invalid_argument("--size-budget must be a size like 200MiB or a factor like 1.5x, got '" + out.size_budget +
                            "'");
  const auto time = parse_budget(out.time_budget, fastest_ms, false);
  if (!time)
    return invalid_argument("--time-budget must be milliseconds like 40ms or a factor like 1.5x, got '" +
                            out.time_budget + "'");
  return std::pair{*size, *time};
}

void add_bench_options(CLI::App& app, BenchArgs& a) {
  app.add_option("input", a.input, "any input brick-convert accepts, or a .brick file");
  add_sweep_options(app, a);
  add_render_run_options(app, a);
  add_output_options(app, a.out);
  add_import_options(app, a.import);
  brickcli::add_common_options(app, a.common,
                               {.memory = "memory budget of each build (default: the builder's)",
                                .quiet = "no progress line",
                                .json = "print the results as JSON instead of tables"});
}

std::string bench_help_footer() {
  const BenchDefaults& q = kQuickRun;
  return std::string(
             "\nExamples:\n"
             "  brick-bench ct.nrrd                                   # the default sweep, tables on the terminal\n"
             "  brick-bench synth:ct:512x512x512:i16 --quick --plots plots/ --csv ct.csv\n"
             "  brick-bench brain.nii.gz --brick 32,64,128 --codec lz4,zstd:3 --ghost 1 --json > brain.json\n"
             "  brick-bench sim.h5 --lossy zfp:1e-4,zfp:1e-2,quantize:8 --size-budget 200MiB --time-budget 50ms\n\n"
             "What is swept: the base setting (brick 64, lz4, ghost 1 where listed, else each list's first; the first\n"
             "layout), then each value of each list with the others at the base; --full-grid: every combination.\n"
             "Storage: file bytes, ratio = level-0 input bytes / file bytes, ghost overhead measured = stored voxels "
             "with\n"
             "ghosts / inner voxels over every brick of every level, beside the formula ((b+2g)/b)^3 for an interior\n"
             "cubic brick (edge bricks make the measured value larger), stored bytes per level.\n"
             "Build: each build runs in a forked child (build_file from the importer, or from a .brick input's level "
             "0);\n"
             "its wall time, input MB/s and peak RSS (wait4's ru_maxrss: the child's own) are reported.\n"
             "Render: the viewer's RenderSession (ray-guided, --pool, frame-aware) renders a rotation (--views\n"
             "azimuths, elevation 20) and a zoom-in (--zoom-views, zoom 0.5 to 4) to convergence; ms/frame is the "
             "median\n"
             "over views of the median of --steady-frames re-renders with the view's bricks resident (Table 3.1).\n"
             "Served: the largest brick size's file rendered with each smaller size served by the rebricker (Fig. "
             "3.4).\n"
             "Read: the bricks each path paged, read in that order on one thread: Reader::read_stored_bytes after the\n"
             "file's page cache was dropped (fdatasync + posix_fadvise DONTNEED, verified with mincore; 'cold' is "
             "left\n"
             "empty where it could not be dropped), again warm, and Reader::read_brick warm; decode = that - warm "
             "I/O.\n"
             "Lossy (float data only; integer data is reported and skipped): zfp:R = zfp accuracy R x the data "
             "range,\n"
             "quantize:8|16; size, level-0 decode MB/s, max abs error and PSNR (peak = data range) of level 0 "
             "against\n"
             "the lossless base, PSNR of the first rotation image against the lossless render.\n"
             "Trades: --lod-bias and --rate on the base file, first rotation view: ms/frame against the image PSNR\n"
             "to lod-bias 0 (rate 1) and to the highest rate.\n"
             "Recommendation: among lossless settings that converged, the fastest rotation within --size-budget and\n"
             "the smallest file within --time-budget (a size/ms, or Nx = N times the smallest/fastest measured).\n") +
         "--quick: " + q.size + ", brick " + q.bricks + ", codec " + q.codecs + ", ghost " + q.ghosts + ", " +
         std::to_string(q.views) + " + " + std::to_string(q.zoom_views) + " views, " + std::to_string(q.steady_frames) +
         " steady frames,\nlossy " + q.lossy + ", lod-bias " + q.lod_bias + ", rate " + q.rates +
         " (each unless given).\n\n";
}

brickfmt::Result<BenchRequest> resolve_request(const BenchArgs& a) {
  if (a.input.empty()) return invalid_argument("give an input volume (anything brick-convert reads, or a .brick file)");
  const BenchDefaults& d = a.quick ? kQuickRun : kFullRun;
  BenchRequest q;
  BRICKFMT_ASSIGN_OR_RETURN(q.lists, parse_sweep(a.bricks.value_or(d.bricks), a.codecs.value_or(d.codecs),
                                                 a.ghosts.value_or(d.ghosts), a.layouts));
  q.lists.full_grid = a.full_grid;
  BRICKFMT_RETURN_IF_ERROR(resolve_trades(a, d, &q));
  BRICKFMT_RETURN_IF_ERROR(resolve_render(a, d, &q));
  BRICKFMT_ASSIGN_OR_RETURN(q.build, common_build_options(a.common));
  BRICKFMT_ASSIGN_OR_RETURN(q.input, resolve_input(a.input, a.import, a.common.threads));
  q.lossy = a.lossy.value_or(d.lossy);
  q.out = a.out;
  q.common = a.common;
  BRICKFMT_RETURN_IF_ERROR(check_deferred(q));
  return q;
}

}  // namespace brickbench
