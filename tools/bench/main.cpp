// brick-bench: sweeps brick size, codec, ghost width and layout on one input
// and measures what each setting costs and buys — storage, build, reads (I/O
// apart from decoding), ray-guided rendering through the viewer's library,
// small bricks served by the rebricker, lossy coding against lossless, and the
// level-of-detail bias and sampling rate against image error — then prints
// tables, writes CSV/JSON/PNG charts and recommends a setting.
#include <malloc.h>
#include <sys/utsname.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "atomic_output.hpp"
#include "bench_build.hpp"
#include "bench_metrics.hpp"
#include "bench_read.hpp"
#include "bench_render.hpp"
#include "bench_results.hpp"
#include "bench_sweep.hpp"
#include "brickfmt/brick_source.hpp"
#include "brickfmt/reader.hpp"
#include "cli_common.hpp"
#include "cli_parse.hpp"
#include "image_io.hpp"

using namespace brickcli;
using namespace brickbench;

namespace {

int fail(const brickfmt::Status& s) { return report_failure("brick-bench", s); }
int usage(const std::string& m) { return fail(brickfmt::invalid_argument(m)); }

std::string machine_text() {
  std::string model;
  std::ifstream cpu("/proc/cpuinfo");
  for (std::string line; std::getline(cpu, line);)
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  std::string load;
  std::ifstream la("/proc/loadavg");
  la >> load;
  return std::to_string(::sysconf(_SC_NPROCESSORS_ONLN)) + " cores (" + model + "), load " + load;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
  return buf;
}

std::vector<double> parse_doubles(const std::string& text, const char* what, bool* ok) {
  std::vector<double> out;
  for (const std::string& s : split_list(text)) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (*end != '\0' || !std::isfinite(v)) *ok = false;
    out.push_back(v);
  }
  if (out.empty()) *ok = false;
  (void)what;
  return out;
}

// Storage numbers of a built file.
brickfmt::Status fill_storage(const std::string& path, Row* row) {
  BRICKFMT_ASSIGN_OR_RETURN(brickfmt::Reader reader, brickfmt::Reader::open(path));
  const brickfmt::FileDescription& d = reader.description();
  row->file_bytes = reader.file_bytes();
  row->brick = static_cast<std::uint32_t>(d.brick_inner[0]);
  row->ghost = d.ghost;
  row->codec = brickfmt::to_string(d.codec);
  row->layout = brickfmt::layout_name(d.layout);
  row->input_bytes = brickfmt::product(d.volume.dims) * d.volume.voxel_bytes();
  row->ghost_formula = ghost_overhead_formula(d.brick_inner, d.ghost);
  row->ghost_measured = ghost_overhead_measured(d.levels, d.brick_inner, d.ghost);
  row->level_bytes.clear();
  for (std::size_t k = 0; k < reader.level_count(); ++k) {
    std::uint64_t b = 0;
    for (const brickfmt::BrickRecord& r : reader.bricks(k)) b += r.stored_bytes;
    row->level_bytes.push_back(b);
  }
  return brickfmt::Status::ok();
}

}  // namespace

int main(int argc, char** argv) {
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  CLI::App app{
      "brick-bench: measure brick size, codec, ghost width, layout, lossy coding, level-of-detail bias and "
      "sampling rate on one volume (storage, build, read, render) and recommend a setting."};
  app.footer(
      std::string(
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
          "Build: each build runs in a forked child (build_file from the importer, or from a .brick input's level 0);\n"
          "its wall time, input MB/s and peak RSS (wait4's ru_maxrss: the child's own) are reported.\n"
          "Render: the viewer's RenderSession (ray-guided, pool 1GiB, frame-aware) renders a rotation (--views\n"
          "azimuths, elevation 20) and a zoom-in (--zoom-views, zoom 0.5 to 4) to convergence; ms/frame is the median\n"
          "over views of the median of --steady-frames re-renders with the view's bricks resident (Table 3.1).\n"
          "Served: the largest brick size's file rendered with each smaller size served by the rebricker (Fig. 3.4).\n"
          "Read: the bricks each path paged, read in that order on one thread: Reader::read_stored_bytes after the\n"
          "file's page cache was dropped (fdatasync + posix_fadvise DONTNEED, verified with mincore; 'cold' is left\n"
          "empty where it could not be dropped), again warm, and Reader::read_brick warm; decode = that - warm I/O.\n"
          "Lossy (float data only; integer data is reported and skipped): zfp:R = zfp accuracy R x the data range,\n"
          "quantize:8|16; size, level-0 decode MB/s, max abs error and PSNR (peak = data range) of level 0 against\n"
          "the lossless base, PSNR of the first rotation image against the lossless render.\n"
          "Trades: --lod-bias and --rate on the base file, first rotation view: ms/frame against the image PSNR\n"
          "to lod-bias 0 (rate 1) and to the highest rate.\n"
          "Recommendation: among lossless settings that converged, the fastest rotation within --size-budget and\n"
          "the smallest file within --time-budget (a size/ms, or Nx = N times the smallest/fastest measured).\n"
          "--quick: 640x360, brick 32,64,128, codec lz4,zstd:1, ghost 1, 3 + 3 views, 2 steady frames,\n"
          "lossy zfp:1e-3,quantize:8, lod-bias 0,1, rate 1,2 (each unless given).\n\n") +
      kExitCodeHelp);
  std::string input, bricks = "16,32,64,128,256", codecs = "none,lz4,zstd:1,zstd:9,bzip2:9", ghosts = "0,1,2",
                     layouts = "hilbert", lossy = "zfp:1e-4,zfp:1e-3,zfp:1e-2,quantize:16,quantize:8",
                     lod_bias = "0,0.5,1,2", rates = "0.5,1,2", size = "1920x1080", tf = "grey", pool = "1GiB", work,
                     csv, plots, size_budget = "1.25x", time_budget = "1.25x", memory;
  std::string dims, type, spacing, series, variable, dataset;
  unsigned views = 8, zoom_views = 5, steady = 3, threads = 0;
  bool quick = false, full_grid = false, json = false, quiet = false, keep = false;
  app.add_option("input", input, "any input brick-convert accepts, or a .brick file");
  auto* o_brick = app.add_option("--brick", bricks, "inner brick sizes, cubic (default 16,32,64,128,256)");
  auto* o_codec = app.add_option("--codec", codecs, "lossless codecs (default none,lz4,zstd:1,zstd:9,bzip2:9)");
  auto* o_ghost = app.add_option("--ghost", ghosts, "ghost widths 0..4 (default 0,1,2)");
  app.add_option("--layout", layouts, "brick orders on disk: scanline, morton, hilbert, random (default hilbert)");
  app.add_flag("--full-grid", full_grid, "every combination instead of one list at a time");
  auto* o_lossy = app.add_option("--lossy", lossy,
                                 "lossy settings for float data: zfp:R (R x range), quantize:8|16; 'none' to skip");
  auto* o_bias = app.add_option("--lod-bias", lod_bias, "level-of-detail biases (default 0,0.5,1,2)");
  auto* o_rate = app.add_option("--rate", rates, "sampling rates, samples per voxel (default 0.5,1,2)");
  auto* o_size = app.add_option("--size", size, "render size WxH (default 1920x1080)");
  auto* o_views = app.add_option("--views", views, "views of the rotation (default 8)");
  auto* o_zoom = app.add_option("--zoom-views", zoom_views, "views of the zoom-in (default 5)");
  auto* o_steady = app.add_option("--steady-frames", steady, "timed re-renders per converged view (default 3)");
  app.add_option("--tf", tf, "transfer function preset or file (default grey)");
  app.add_option("--pool", pool, "renderer's brick pool (default 1GiB)");
  app.add_flag("--quick", quick, "a small, fast run (see below)");
  app.add_option("--work", work, "directory for the temporary files (default: a new one in $TMPDIR or /tmp)");
  app.add_flag("--keep", keep, "keep the built files in --work");
  app.add_option("--memory", memory, "memory budget of each build (default: the builder's)");
  app.add_option("--csv", csv, "write one row per setting to this CSV file");
  app.add_option("--plots", plots, "write one PNG line chart per trade into this directory");
  app.add_flag("--json", json, "print the results as JSON instead of tables");
  app.add_option("--size-budget", size_budget,
                 "file size budget for the recommendation: SIZE or Nx the smallest (1.25x)");
  app.add_option("--time-budget", time_budget, "render time budget: MS or Nx the fastest (1.25x)");
  app.add_option("--threads", threads, "worker threads (default: all cores)");
  app.add_option("--dims", dims, "raw input: X,Y,Z");
  app.add_option("--type", type, "raw input: voxel type (u8 ... f64)");
  app.add_option("--spacing", spacing, "override the input's spacing X,Y,Z");
  app.add_option("--series", series, "DICOM series (UID or number)");
  app.add_option("--variable", variable, "netCDF variable");
  app.add_option("--dataset", dataset, "HDF5 dataset");
  app.add_flag("-q,--quiet", quiet, "no progress line");
  app.set_version_flag("--version", version_string());
  if (auto stop = parse_command_line(app, argc, argv)) return *stop;
  if (input.empty()) return usage("give an input volume (anything brick-convert reads, or a .brick file)");
  if (quick) {
    if (!o_brick->count()) bricks = "32,64,128";
    if (!o_codec->count()) codecs = "lz4,zstd:1";
    if (!o_ghost->count()) ghosts = "1";
    if (!o_lossy->count()) lossy = "zfp:1e-3,quantize:8";
    if (!o_bias->count()) lod_bias = "0,1";
    if (!o_rate->count()) rates = "1,2";
    if (!o_size->count()) size = "640x360";
    if (!o_views->count()) views = 3;
    if (!o_zoom->count()) zoom_views = 3;
    if (!o_steady->count()) steady = 2;
  }
  auto lists = parse_sweep(bricks, codecs, ghosts, layouts);
  if (!lists) return fail(lists.status());
  lists->full_grid = full_grid;
  bool ok = true;
  const std::vector<double> biases = parse_doubles(lod_bias, "--lod-bias", &ok);
  if (!ok) return usage("--lod-bias must be a list of numbers, got '" + lod_bias + "'");
  const std::vector<double> rate_list = parse_doubles(rates, "--rate", &ok);
  if (!ok) return usage("--rate must be a list of numbers, got '" + rates + "'");
  for (double r : rate_list)
    if (!(r > 0 && r <= 64)) return usage("--rate values must be in (0, 64]");
  RenderConfig rc;
  {
    unsigned w = 0, h = 0;
    char x = 0;
    if (std::sscanf(size.c_str(), "%u%c%u", &w, &x, &h) != 3 || (x != 'x' && x != 'X') || w == 0 || h == 0 ||
        w > 16384 || h > 16384)
      return usage("--size must be WxH (1..16384), got '" + size + "'");
    rc.width = w;
    rc.height = h;
  }
  if (views == 0 || zoom_views == 0 || steady == 0)
    return usage("--views, --zoom-views and --steady-frames must be at least 1");
  rc.tf = tf;
  rc.steady_frames = steady;
  auto pool_bytes = parse_size(pool);
  if (!pool_bytes || *pool_bytes == 0) return usage("--pool must be a size like 512MiB");
  rc.pool_bytes = *pool_bytes;
  brickfmt::BuildOptions common;
  common.threads = threads;
  if (!memory.empty()) {
    auto m = parse_size(memory);
    if (!m || *m == 0) return usage("--memory must be a size like 512MiB");
    common.memory_budget = *m;
  }
  InputSpec in;
  in.path = input;
  in.is_brick = is_brick_file(input);
  in.import.threads = threads;
  if (!dims.empty()) {
    in.import.dims = parse_vec3u(dims, false);
    if (!in.import.dims) return usage("--dims must be X,Y,Z");
  }
  if (!type.empty()) {
    in.import.type = brickfmt::parse_voxel_type(type);
    if (!in.import.type) return usage("--type: unknown voxel type '" + type + "'");
  }
  if (!spacing.empty()) {
    in.import.spacing = parse_vec3d(spacing, true);
    if (!in.import.spacing) return usage("--spacing must be X,Y,Z");
  }
  if (!variable.empty()) in.import.variable = variable;
  if (!dataset.empty()) in.import.dataset = dataset;
  in.import.series = series;

  auto desc = describe_input(in);
  if (!desc) return fail(desc.status());
  install_interrupt_handler();

  std::filesystem::path dir;
  bool made_dir = false;
  {
    std::error_code ec;
    if (!work.empty()) {
      dir = work;
      std::filesystem::create_directories(dir, ec);
    } else {
      const char* t = std::getenv("TMPDIR");
      std::string tmpl = std::string(t && *t ? t : "/tmp") + "/brick-bench-XXXXXX";
      if (!::mkdtemp(tmpl.data())) return fail(brickfmt::io_error(tmpl + ": cannot create the work directory"));
      dir = tmpl;
      made_dir = true;
    }
    if (ec) return fail(brickfmt::io_error(dir.string() + ": " + ec.message()));
  }
  std::vector<std::string> to_delete;
  auto cleanup = [&]() {
    std::error_code ec;
    if (!keep) {
      for (const auto& f : to_delete) std::filesystem::remove(f, ec);
      if (made_dir) std::filesystem::remove(dir, ec);
    }
  };
  auto bail = [&](const brickfmt::Status& s) {
    cleanup();
    if (s.code() == brickfmt::ErrorCode::kCancelled) {
      std::fprintf(stderr, "brick-bench: interrupted\n");
      return int(kExitCancelled);
    }
    return fail(s);
  };

  RunInfo info;
  info.input = input;
  for (int i = 0; i < argc; ++i) info.command += (i ? " " : "") + std::string(i ? argv[i] : "brick-bench");
  info.machine = machine_text();
  info.started = utc_now();
  info.volume = std::to_string(desc->dims[0]) + "x" + std::to_string(desc->dims[1]) + "x" +
                std::to_string(desc->dims[2]) + " " + brickfmt::voxel_type_name(desc->type);
  info.width = rc.width;
  info.height = rc.height;
  info.rotation_views = views;
  info.zoom_views = zoom_views;
  info.steady_frames = steady;
  info.tf = tf;
  const bool progress = !quiet;
  const bool is_float = brickfmt::voxel_type_is_float(desc->type);

  // 1. Builds, each in a child; all before this process starts any worker thread (fork safety).
  std::vector<Setting> settings = sweep_settings(*lists, common);
  const Setting base = settings.front();
  info.base = base.name;
  std::vector<Row> rows;
  std::vector<std::string> paths;
  auto build_one = [&](const Setting& s, std::size_t i, std::size_t n) -> brickfmt::Status {
    const std::string path = (dir / ("setting-" + std::to_string(paths.size()) + ".brick")).string();
    to_delete.push_back(path);
    BRICKFMT_ASSIGN_OR_RETURN(
        BuildResult b,
        build_in_child(in, s.options, path, "build " + std::to_string(i + 1) + "/" + std::to_string(n) + " " + s.name,
                       progress));
    Row r;
    r.kind = s.lossy ? RowKind::kLossy : RowKind::kGrid;
    r.name = s.name;
    r.build = b;
    BRICKFMT_RETURN_IF_ERROR(fill_storage(path, &r));
    rows.push_back(r);
    paths.push_back(path);
    return brickfmt::Status::ok();
  };
  for (std::size_t i = 0; i < settings.size(); ++i)
    if (auto s = build_one(settings[i], i, settings.size()); !s) return bail(s);
  std::vector<Setting> lossy_list;
  if (!is_float) {
    info.lossy_note = std::string("Lossy settings skipped: the data are ") + brickfmt::voxel_type_name(desc->type) +
                      " (integers); zfp and quantisation apply to float32/float64 volumes only.";
  } else if (lossy == "none" || lossy.empty()) {
    info.lossy_note = "Lossy settings skipped (--lossy none).";
  } else {
    auto vol = brickview::open_volume(brickview::VolumeOpenOptions{paths.front()});
    if (!vol) return bail(vol.status());
    auto l = lossy_settings(lossy, base, (*vol)->hi - (*vol)->lo);
    if (!l) return bail(l.status());
    lossy_list = *l;
    for (std::size_t i = 0; i < lossy_list.size(); ++i)
      if (auto s = build_one(lossy_list[i], i, lossy_list.size()); !s) return bail(s);
  }

  std::optional<tbb::global_control> threads_control;
  if (threads > 0) threads_control.emplace(tbb::global_control::max_allowed_parallelism, threads);

  // 2. Read and render each lossless setting.
  ProgressLine line(progress);
  const auto rotation = rotation_path(views, rc);
  const auto zoom = zoom_path(zoom_views, rc);
  brickview::Image base_image;
  std::size_t grid_rows = 0;
  for (const Row& r : rows) grid_rows += r.kind == RowKind::kGrid;
  bool any_cold = false;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    Row& r = rows[i];
    if (r.kind != RowKind::kGrid) continue;
    auto measure = [&](const std::vector<brickview::CameraSpec>& path,
                       const char* what) -> brickfmt::Result<SequenceRow> {
      line.update(double(i) / double(grid_rows), 0, "render " + r.name + ": " + what);
      BRICKFMT_ASSIGN_OR_RETURN(SequenceResult sr, render_sequence(brickview::VolumeOpenOptions{paths[i]}, path, rc));
      line.update(double(i) / double(grid_rows), 0, "read " + r.name + ": " + what);
      BRICKFMT_ASSIGN_OR_RETURN(brickfmt::Reader reader, brickfmt::Reader::open(paths[i]));
      BRICKFMT_ASSIGN_OR_RETURN(ReadResult rr, time_reads(reader, paths[i], sr.bricks));
      any_cold = any_cold || rr.cold;
      return SequenceRow{std::move(sr), rr};
    };
    auto a = measure(rotation, "rotation");
    if (!a) return bail(a.status());
    auto z = measure(zoom, "zoom-in");
    if (!z) return bail(z.status());
    if (i == 0) base_image = a->render.first_image;
    r.rotation = std::move(*a);
    r.zoom = std::move(*z);
    r.rotation->render.bricks.clear();
    r.zoom->render.bricks.clear();
  }
  info.cold_possible = any_cold;

  // 3. Small bricks served by the rebricker from the largest stored ones.
  {
    const std::uint32_t largest = lists->bricks.back();
    std::optional<std::size_t> source;
    for (std::size_t i = 0; i < rows.size(); ++i)
      if (rows[i].kind == RowKind::kGrid && rows[i].brick == largest && rows[i].ghost == base.options.ghost &&
          rows[i].codec == brickfmt::to_string(base.options.chain.codec) &&
          rows[i].layout == brickfmt::layout_name(base.options.layout))
        source = i;
    if (source)
      for (std::uint32_t b : lists->bricks) {
        if (b >= largest) continue;
        Row r;
        r.kind = RowKind::kServed;
        r.name = "b" + std::to_string(largest) + " served as " + std::to_string(b) + " g" +
                 std::to_string(base.options.ghost);
        r.brick = largest;
        r.served = b;
        r.ghost = base.options.ghost;
        r.codec = rows[*source].codec;
        r.layout = rows[*source].layout;
        r.file_bytes = rows[*source].file_bytes;
        r.input_bytes = rows[*source].input_bytes;
        brickview::VolumeOpenOptions vo{paths[*source]};
        vo.serve_inner = {b, b, b};
        line.update(0.9, 0, r.name);
        auto a = render_sequence(vo, rotation, rc);
        if (!a) return bail(a.status());
        auto z = render_sequence(vo, zoom, rc);
        if (!z) return bail(z.status());
        a->bricks.clear();
        z->bricks.clear();
        r.rotation = SequenceRow{std::move(*a), std::nullopt};
        r.zoom = SequenceRow{std::move(*z), std::nullopt};
        rows.push_back(std::move(r));
      }
  }

  // 4. Lossy against the lossless base: data error of level 0, decode speed, image error.
  {
    auto base_reader = brickfmt::Reader::open(paths.front());
    if (!base_reader) return bail(base_reader.status());
    auto rate = decode_level0_rate(*base_reader);
    if (!rate) return bail(rate.status());
    rows.front().decode_mb_s = *rate / 1e6;
    if (!lossy_list.empty()) {
      line.update(0.95, 0, "lossy: reading the lossless level 0");
      auto ref = brickfmt::read_level_as_float(*base_reader, 0, 0, std::uint64_t{1} << 40);
      if (!ref) return bail(ref.status());
      double lo = INFINITY, hi = -INFINITY;
      for (float v : *ref)
        if (std::isfinite(v)) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
      for (std::size_t i = 0; i < rows.size(); ++i) {
        Row& r = rows[i];
        if (r.kind != RowKind::kLossy) continue;
        line.update(0.95, 0, "lossy " + r.name);
        auto reader = brickfmt::Reader::open(paths[i]);
        if (!reader) return bail(reader.status());
        auto dr = decode_level0_rate(*reader);
        if (!dr) return bail(dr.status());
        r.decode_mb_s = *dr / 1e6;
        auto data = brickfmt::read_level_as_float(*reader, 0, 0, std::uint64_t{1} << 40);
        if (!data) return bail(data.status());
        const DataError e = compare_data(*ref, *data, hi - lo);
        r.data_max_abs = e.max_abs;
        r.data_psnr_db = e.psnr_db;
        auto img = render_sequence(brickview::VolumeOpenOptions{paths[i]}, {rotation.front()}, rc);
        if (!img) return bail(img.status());
        auto d = brickview::compare_images(base_image, img->first_image);
        if (!d) return bail(d.status());
        r.image_psnr_db = d->psnr_db;
      }
    }
  }

  // 5. Level-of-detail bias and sampling rate against image error, first rotation view of the base.
  {
    auto trade = [&](RowKind kind, const std::vector<double>& values, double reference) -> brickfmt::Status {
      std::vector<Row> out;
      std::optional<brickview::Image> ref_image;
      for (double v : values) {
        RenderConfig c = rc;
        if (kind == RowKind::kLodBias)
          c.settings.lod_bias = v;
        else
          c.settings.rate = v;
        line.update(0.98, 0, std::string(row_kind_name(kind)) + " " + std::to_string(v));
        BRICKFMT_ASSIGN_OR_RETURN(SequenceResult sr,
                                  render_sequence(brickview::VolumeOpenOptions{paths.front()}, {rotation.front()}, c));
        if (v == reference) ref_image = sr.first_image;
        Row r;
        r.kind = kind;
        r.name = std::string(row_kind_name(kind)) + " " + std::to_string(v);
        r.parameter = v;
        r.brick = rows.front().brick;
        r.ghost = rows.front().ghost;
        r.rotation = SequenceRow{std::move(sr), std::nullopt};
        out.push_back(std::move(r));
      }
      for (Row& r : out) {
        if (ref_image) {
          BRICKFMT_ASSIGN_OR_RETURN(brickview::ImageDifference d,
                                    brickview::compare_images(*ref_image, r.rotation->render.first_image));
          r.image_psnr_db = d.psnr_db;
        }
        r.rotation->render.bricks.clear();
        rows.push_back(std::move(r));
      }
      return brickfmt::Status::ok();
    };
    const double bias_ref = std::find(biases.begin(), biases.end(), 0.0) != biases.end() ? 0.0 : biases.front();
    if (auto s = trade(RowKind::kLodBias, biases, bias_ref); !s) return bail(s);
    if (auto s = trade(RowKind::kRate, rate_list, *std::max_element(rate_list.begin(), rate_list.end())); !s)
      return bail(s);
  }
  line.finish();
  cleanup();

  // 6. Budgets, outputs.
  double smallest = INFINITY, fastest = INFINITY;
  for (const Row& r : rows)
    if (r.kind == RowKind::kGrid && r.rotation && r.rotation->render.converged) {
      smallest = std::min(smallest, double(r.file_bytes));
      fastest = std::min(fastest, r.rotation->render.steady_ms);
    }
  auto sb = parse_budget(size_budget, std::isfinite(smallest) ? smallest : 0, true);
  if (!sb) return usage("--size-budget must be a size like 200MiB or a factor like 1.5x, got '" + size_budget + "'");
  auto tb = parse_budget(time_budget, std::isfinite(fastest) ? fastest : 0, false);
  if (!tb)
    return usage("--time-budget must be milliseconds like 40ms or a factor like 1.5x, got '" + time_budget + "'");
  info.size_budget = *sb;
  info.time_budget = *tb;
  info.size_budget_text = size_budget;
  info.time_budget_text = time_budget;
  if (!csv.empty())
    if (auto s = write_file_atomically(csv, csv_text(rows)); !s) return fail(s);
  std::vector<std::string> charts;
  if (!plots.empty()) {
    auto w = write_plots(plots, info, rows);
    if (!w) return fail(w.status());
    charts = *w;
  }
  if (json) {
    nlohmann::json j = results_json(info, rows);
    j["plots"] = charts;
    std::cout << j.dump(2) << "\n";
  } else {
    print_tables(stdout, info, rows);
    if (!charts.empty()) {
      std::printf("\nCharts:");
      for (const auto& c : charts) std::printf(" %s", c.c_str());
      std::printf("\n");
    }
  }
  return kExitOk;
}
