// brick-view: renders a .brick file to PNG on the CPU with the dissertation's
// ray-guided algorithm (ch. 3, Algorithm 1), pages bricks into a fixed pool
// between frames until no ray misses one, and reports what the scene needed.
// --reference renders the brute-force ground truth; --compare measures PSNR.
#include <malloc.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "atomic_output.hpp"
#include "cli_common.hpp"
#include "cli_parse.hpp"
#include "image_io.hpp"
#include "render_session.hpp"
#include "series_frames.hpp"
#include "stats_json.hpp"
#include "volume_setup.hpp"

using namespace brickcli;
using namespace brickview;

namespace {

int fail(const brickfmt::Status& s) { return report_failure("brick-view", s); }
int usage(const std::string& m) { return fail(brickfmt::invalid_argument(m)); }

// "out.png" → "out-003.png" for view 3 of a sequence.
std::string numbered(const std::string& path, std::uint32_t i, std::uint32_t n) {
  if (n <= 1) return path;
  const std::filesystem::path p(path);
  char num[16];
  std::snprintf(num, sizeof num, "-%03u", i);
  return (p.parent_path() / (p.stem().string() + num + p.extension().string())).string();
}

// Prints the PSNR of `image` against the PNG at `other`.
brickfmt::Status print_comparison(const Image& image, const std::string& other) {
  BRICKFMT_ASSIGN_OR_RETURN(Image b, read_image(other));
  BRICKFMT_ASSIGN_OR_RETURN(ImageDifference d, compare_images(image, b));
  std::printf("PSNR %s dB against %s, max channel error %.0f/255\n",
              std::isinf(d.psnr_db) ? "inf" : std::to_string(d.psnr_db).c_str(), other.c_str(), d.max_channel_error);
  return brickfmt::Status::ok();
}

int compare_files(const std::string& a, const std::string& b, bool json) {
  auto ia = read_image(a);
  if (!ia) return fail(ia.status());
  auto ib = read_image(b);
  if (!ib) return fail(ib.status());
  auto d = compare_images(*ia, *ib);
  if (!d) return fail(d.status());
  if (json) {
    std::cout << nlohmann::json{{"a", a},
                                {"b", b},
                                {"psnr_db",
                                 std::isinf(d->psnr_db) ? nlohmann::json("inf") : nlohmann::json(d->psnr_db)},
                                {"max_channel_error", d->max_channel_error},
                                {"mean_abs_error", d->mean_abs_error},
                                {"differing_pixels", d->differing_pixels}}
                     .dump(2)
              << "\n";
  } else {
    std::printf("PSNR %s dB, max channel error %.0f/255, mean %.4f/255, %llu of %llu pixels differ\n",
                std::isinf(d->psnr_db) ? "inf" : std::to_string(d->psnr_db).c_str(), d->max_channel_error,
                d->mean_abs_error, (unsigned long long)d->differing_pixels, (unsigned long long)ia->width * ia->height);
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  CLI::App app{
      "brick-view: render a .brick file to PNG with the ray-guided CPU renderer (or the brute-force reference)."};
  app.footer(
      std::string("\nExamples:\n"
                  "  brick-view ct.brick -o ct.png --tf ct-bone --shading\n"
                  "  brick-view ct.brick -o ref.png --reference --size 800x600\n"
                  "  brick-view ct.brick -o guided.png --size 800x600 --compare ref.png\n"
                  "  brick-view ct.brick -o turn.png --frames 36 --stats stats.json --pool 256MiB\n"
                  "  brick-view ct.brick -o ct.png --serve-brick 16 --classify classes.png\n"
                  "  brick-view --compare a.png b.png\n"
                  "  brick-view out.series.json -o frame.png     one image per time step: frame-0000.png, ...\n"
                  "  brick-view out.series.json --step 12 -o s12.png --frames 36\n\n"
                  "Camera: orbits the volume's centre; azimuth about the volume's z axis (0 looks along +y),\n"
                  "elevation above its xy plane; --distance in bounding-sphere radii (default: the sphere fits).\n"
                  "Transfer functions: presets ") +
      tf_preset_names() +
      ", or a file of 'x r g b a' lines\n(first line 'domain normalized|physical') or JSON {\"domain\":..., "
      "\"points\": [[x,r,g,b,a],...]}.\n"
      "Opacity is per level-0 voxel and corrected for the sampling rate.\n\n" +
      kExitCodeHelp);
  std::string input, output, size = "1920x1080", tf_name = "grey", mode = "dvr", strategy = "greedy",
                             policy = "frame-aware";
  std::string pool = "1GiB", cache = "512MiB", serve_brick, progress_dir, classify, stats_path, range_text;
  std::vector<std::string> compare;
  double azimuth = 30, elevation = 20, distance = 0, zoom = 1, zoom_to = 0, fov = 30, rate = 1, lod_bias = 0,
         ert = 0.99;
  std::optional<double> iso;
  int serve_ghost = -1;
  unsigned frames = 1, max_frames = 500, threads = 0, component = 0, steady_frames = 0;
  std::size_t missing_capacity = 16384;
  std::string print_tf;
  bool shading = false, reference = false, quiet = false, json = false;
  app.add_option("input", input, "the .brick file, or a series manifest (spec/SERIES.md)");
  app.add_option("-o,--output", output, "the converged image (PNG); numbered per view with --frames");
  app.add_option("--azimuth", azimuth, "degrees (default 30)");
  app.add_option("--elevation", elevation, "degrees (default 20)");
  app.add_option("--distance", distance, "camera distance in bounding-sphere radii (default: fit)");
  app.add_option("--zoom", zoom, "divides the distance (default 1)");
  app.add_option("--zoom-to", zoom_to, "with --frames: zoom of the last view (a zoom-in sequence)");
  app.add_option("--fov", fov, "vertical field of view, degrees (default 30)");
  app.add_option("--size", size, "WxH (default 1920x1080)");
  app.add_option("--frames", frames, "views in a full turn of azimuth (default 1); with a series: one per step");
  std::optional<std::int64_t> step;
  app.add_option("--step", step, "K: with a series manifest, render only step K (default: every step)");
  app.add_option("--tf", tf_name, "transfer function: preset or file (default grey)");
  app.add_option("--range", range_text,
                 "LO,HI: stored values the normalized transfer function spans (default: the data's)");
  app.add_option("--mode", mode, "dvr | mip | iso (default dvr)");
  app.add_option("--iso", iso, "isosurface value, physical units (default: mid-range)");
  app.add_flag("--shading", shading, "gradient (Phong) shading; use ghost >= 2 for seam-free gradients");
  app.add_option("--rate", rate, "samples per voxel of the level sampled (default 1)");
  app.add_option("--lod-bias", lod_bias, "levels of detail: > 0 coarser and faster, < 0 finer (default 0)");
  app.add_option("--ert", ert, "early ray termination opacity (default 0.99)");
  app.add_option("--strategy", strategy, "greedy | global brick requests (default greedy)");
  app.add_option("--pool", pool, "brick pool budget (default 1GiB)");
  app.add_option("--policy", policy, "frame-aware | lru pool eviction (default frame-aware)");
  app.add_option("--missing-capacity", missing_capacity, "entries of the missing-brick set (default 16384)");
  app.add_option("--max-frames", max_frames, "frames per view before giving up (default 500)");
  app.add_option("--steady-frames", steady_frames,
                 "after each view converges, time this many re-renders with its bricks resident");
  app.add_option("--serve-brick", serve_brick, "serve bricks of this inner size through the rebricker (N or X,Y,Z)");
  app.add_option("--serve-ghost", serve_ghost, "ghost of the served bricks (default: the file's)");
  app.add_option("--cache", cache, "the rebricker's cache of stored bricks (default 512MiB)");
  app.add_option("--component", component, "which component to render (default 0)");
  app.add_option("--progress-frames", progress_dir, "write every intermediate frame into this directory");
  app.add_option("--classify", classify,
                 "PNG: each pixel by what its ray met (blue skipped, green saturated, red dense)");
  app.add_option("--stats", stats_path, "JSON: per-frame and overall numbers");
  app.add_option("--print-tf", print_tf,
                 "print a preset (or 'all': every preset, by name) as JSON and exit (the web viewer's table)");
  app.add_flag("--reference", reference, "render the brute-force level-0 ground truth instead");
  app.add_option("--compare", compare, "A.png [B.png]: PSNR of the rendered image against A, or of A against B")
      ->expected(1, 2);
  app.add_option("--threads", threads, "worker threads (default: all cores)");
  app.add_flag("-q,--quiet", quiet, "no progress or summary");
  app.add_flag("--json", json, "print the summary as JSON");
  app.set_version_flag("--version", version_string());
  if (auto stop = parse_command_line(app, argc, argv)) return *stop;
  if (!print_tf.empty()) {
    std::string out;
    for (const std::string& name : tf_preset_list()) {
      if (print_tf != "all" && print_tf != name) continue;
      const std::string spec = tf_spec_json(*tf_preset(name));
      out += print_tf == "all" ? (out.empty() ? "{" : ",") + nlohmann::json(name).dump() + ":" + spec : spec;
    }
    if (out.empty()) return fail(tf_preset(print_tf).status());
    std::cout << out << (print_tf == "all" ? "}" : "") << "\n";
    return kExitOk;
  }
  if (input.empty()) {
    if (compare.size() == 2) return compare_files(compare[0], compare[1], json);
    return usage("give a .brick file to render (or --compare A.png B.png)");
  }
  if (output.empty() && stats_path.empty() && classify.empty() && compare.empty())
    return usage("nothing to write: give -o image.png (or --stats, --classify, --compare)");
  if (compare.size() == 2) return usage("--compare with two images takes no input file");

  RenderSettings rs;
  if (mode == "dvr")
    rs.mode = RenderMode::kDvr;
  else if (mode == "mip")
    rs.mode = RenderMode::kMip;
  else if (mode == "iso")
    rs.mode = RenderMode::kIso;
  else
    return usage("--mode must be dvr, mip or iso");
  rs.shading = shading;
  if (!(rate > 0 && rate <= 64)) return usage("--rate must be in (0, 64]");
  if (!(std::abs(lod_bias) <= 64)) return usage("--lod-bias must be within ±64");
  if (!(ert > 0 && ert <= 1)) return usage("--ert must be in (0, 1]");
  rs.rate = rate;
  rs.lod_bias = lod_bias;
  rs.early_termination = ert;
  rs.component = component;
  SessionOptions so;
  if (strategy == "greedy")
    so.strategy = RequestStrategy::kGreedy;
  else if (strategy == "global")
    so.strategy = RequestStrategy::kGlobal;
  else
    return usage("--strategy must be greedy or global");
  if (policy == "frame-aware")
    so.policy = brickfmt::CachePolicy::kFrameAware;
  else if (policy == "lru")
    so.policy = brickfmt::CachePolicy::kLru;
  else
    return usage("--policy must be frame-aware or lru");
  auto pool_bytes = parse_size(pool);
  if (!pool_bytes || *pool_bytes == 0) return usage("--pool must be a size like 512MiB");
  so.pool_bytes = *pool_bytes;
  so.missing_capacity = missing_capacity;
  so.max_frames = std::max(1u, max_frames);
  so.steady_frames = steady_frames;
  CameraSpec cam;
  {
    unsigned w = 0, h = 0;
    char x = 0;
    if (std::sscanf(size.c_str(), "%u%c%u", &w, &x, &h) != 3 || (x != 'x' && x != 'X') || w == 0 || h == 0 ||
        w > 16384 || h > 16384 || std::uint64_t{w} * h > (std::uint64_t{1} << 26))
      return usage("--size must be WxH, each 1..16384 and at most 64 Mpixels, got '" + size + "'");
    cam.width = w;
    cam.height = h;
  }
  if (!(fov > 0 && fov < 180)) return usage("--fov must be in (0, 180)");
  if (!(zoom > 0) || !(distance >= 0) || !(zoom_to >= 0))
    return usage("--zoom, --zoom-to and --distance must be positive");
  cam.azimuth_deg = azimuth;
  cam.elevation_deg = elevation;
  cam.distance = distance;
  cam.zoom = zoom;
  cam.fov_deg = fov;
  if (frames == 0) return usage("--frames must be at least 1");

  std::optional<tbb::global_control> threads_control;
  if (threads > 0) threads_control.emplace(tbb::global_control::max_allowed_parallelism, threads);

  // A series manifest: --step K renders that step's file; otherwise every step, one image
  // (and stats, classification) per step numbered by its index, all with one value range
  // so that the frames compare.
  brickfmt::SeriesManifest series;
  std::vector<const brickfmt::SeriesStep*> steps;
  if (brickfmt::is_series_manifest(input)) {
    auto m = brickfmt::read_series_manifest(input);
    if (!m) return fail(m.status());
    series = std::move(*m);
    if (auto s = select_steps(series, step, frames, &steps); !s) return fail(s);
  } else if (step) {
    return usage("--step needs a series manifest (spec/SERIES.md), not a single file");
  }
  if (!steps.empty() && steps.size() > 1 && range_text.empty()) {
    auto r = series_value_range(series, steps, component);
    if (!r) return fail(r.status());
    range_text = *r;
  }

  auto render = [&]() -> int {
    VolumeOpenOptions vo;
    vo.path = input;
    vo.component = component;
    vo.serve_ghost = serve_ghost;
    if (!serve_brick.empty()) {
      auto b = parse_vec3u(serve_brick, true);
      if (!b) return usage("--serve-brick must be N or X,Y,Z");
      vo.serve_inner = *b;
    }
    auto cache_bytes = parse_size(cache);
    if (!cache_bytes || *cache_bytes == 0) return usage("--cache must be a size like 512MiB");
    vo.cache_bytes = *cache_bytes;
    auto vol = open_volume(vo);
    if (!vol) return fail(vol.status());
    std::optional<std::pair<double, double>> range;
    if (!range_text.empty()) {
      auto r = parse_vec3d(range_text + ",0", false);
      if (!r || !((*r)[1] > (*r)[0])) return usage("--range must be LO,HI with LO < HI");
      range = std::pair{(*r)[0], (*r)[1]};
    }
    auto tf = make_transfer_function(**vol, tf_name, range);
    if (!tf) return fail(tf.status());
    const double physical_iso = iso ? *iso : ((*vol)->lo + (*vol)->hi) / 2 * (*vol)->slope + (*vol)->intercept;
    rs.iso = (physical_iso - (*vol)->intercept) / (*vol)->slope;
    if (rs.mode == RenderMode::kIso) rs.shading = true;

    install_interrupt_handler();
    const brickfmt::Reader& reader = *(*vol)->reader;
    std::vector<CameraSpec> views;
    for (unsigned i = 0; i < frames; ++i) {
      CameraSpec c = cam;
      c.azimuth_deg = azimuth + 360.0 * i / frames;
      if (zoom_to > 0 && frames > 1) {
        c.azimuth_deg = azimuth;
        c.zoom = zoom * std::pow(zoom_to / zoom, double(i) / (frames - 1));
      }
      views.push_back(c);
    }
    Image image;
    const auto start = std::chrono::steady_clock::now();

    if (reference) {
      std::vector<brickfmt::LevelGeometry> levels;
      for (std::size_t k = 0; k < reader.level_count(); ++k) levels.push_back(reader.level(k));
      // Ground truth holds level 0 whole, as float: at most half the machine's memory.
      const std::uint64_t ram = std::uint64_t(sysconf(_SC_PHYS_PAGES)) * std::uint64_t(sysconf(_SC_PAGE_SIZE));
      auto voxels = brickfmt::read_level_as_float(reader, 0, component, ram / 2);
      if (!voxels) return fail(voxels.status());
      ReferenceRenderer ref(reader.description(), levels, std::move(*voxels), *tf, rs);
      nlohmann::json jviews = nlohmann::json::array();
      for (std::uint32_t i = 0; i < views.size(); ++i) {
        const auto t = std::chrono::steady_clock::now();
        VolumeScene scene(reader.description(), levels, reader.description().brick_inner, 0, rs);
        const FrameCounters c = ref.render(make_camera(views[i], scene.lo(), scene.hi()), image);
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
        if (!output.empty())
          if (auto s = write_png(numbered(output, i, frames), image); !s) return fail(s);
        jviews.push_back({{"view", i}, {"ms", ms}, {"rays", c.rays}, {"samples", c.samples}});
        if (!quiet && !json)
          std::fprintf(stderr, "reference view %u: %.0f ms, %llu rays, %llu samples\n", i, ms,
                       (unsigned long long)c.rays, (unsigned long long)c.samples);
        if (interrupted()) return kExitCancelled;
      }
      if (!compare.empty())
        if (auto s = print_comparison(image, compare[0]); !s) return fail(s);
      if (json) std::cout << nlohmann::json{{"reference", true}, {"views", jviews}}.dump(2) << "\n";
      if (!stats_path.empty())
        if (auto s = write_file_atomically(
                stats_path, nlohmann::json{{"reference", true}, {"input", input}, {"views", jviews}}.dump(2) + "\n");
            !s)
          return fail(s);
      return kExitOk;
    }

    RenderSession session(*(*vol)->source, *tf, rs, so);
    if (auto s = session.init(); !s) return fail(s);
    if (!progress_dir.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(progress_dir, ec);
      if (ec) return fail(brickfmt::io_error(progress_dir + ": cannot create the directory: " + ec.message()));
    }
    ProgressLine progress(!quiet && !json);
    std::vector<ViewRecord> records;
    for (std::uint32_t i = 0; i < views.size(); ++i) {
      auto on_frame = [&](std::uint32_t f, const Image& img) -> brickfmt::Status {
        if (interrupted()) return brickfmt::cancelled("interrupted");
        progress.update(
            double(i) / views.size(), 0,
            "view " + std::to_string(i + 1) + "/" + std::to_string(views.size()) + ", frame " + std::to_string(f + 1));
        if (progress_dir.empty()) return brickfmt::Status::ok();
        char name[64];
        std::snprintf(name, sizeof name, "view%03u-frame%03u.png", i, f);
        return write_png((std::filesystem::path(progress_dir) / name).string(), img);
      };
      auto view = session.render_view(views[i], image, on_frame);
      if (!view) {
        progress.finish();
        if (view.status().code() == brickfmt::ErrorCode::kCancelled) return kExitCancelled;
        return fail(view.status());
      }
      records.push_back(*view);
      if (!output.empty())
        if (auto s = write_png(numbered(output, i, frames), image); !s) return fail(s);
    }
    progress.finish();
    const double total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (!classify.empty()) {
      Image classes;
      session.renderer().classify(classes);
      if (auto s = write_png(classify, classes); !s) return fail(s);
    }
    const nlohmann::json stats = session_stats_json(input, **vol, rs, so, session, records, total_ms);
    if (!stats_path.empty())
      if (auto s = write_file_atomically(stats_path, stats.dump(2) + "\n"); !s) return fail(s);
    int rc = kExitOk;
    for (const ViewRecord& v : records)
      if (!v.converged) rc = kExitFailure;
    if (!compare.empty())
      if (auto s = print_comparison(image, compare[0]); !s) return fail(s);
    if (json) {
      std::cout << stats.at("overall").dump(2) << "\n";
    } else if (!quiet) {
      const auto& o = stats.at("overall");
      std::fprintf(stderr,
                   "%zu view(s), %llu frames, %s; %.0f ms. Working set %llu of %llu bricks (%s of %s decoded), "
                   "%s read from the file\n",
                   records.size(), (unsigned long long)o.at("frames").get<std::uint64_t>(),
                   rc == kExitOk ? "converged" : "NOT converged (pool too small or --max-frames reached)", total_ms,
                   (unsigned long long)o.at("working_set_bricks").get<std::uint64_t>(),
                   (unsigned long long)o.at("dataset_bricks").get<std::uint64_t>(),
                   format_bytes(o.at("working_set_bytes").get<std::uint64_t>()).c_str(),
                   format_bytes(o.at("dataset_bytes").get<std::uint64_t>()).c_str(),
                   format_bytes(o.at("bytes_read").get<std::uint64_t>()).c_str());
    }
    return rc;
  };
  if (steps.empty()) return render();
  const std::string out0 = output, stats0 = stats_path, classify0 = classify;
  int worst = kExitOk;
  for (const brickfmt::SeriesStep* s : steps) {
    input = brickfmt::series_step_path(series, *s);
    output = steps.size() > 1 ? numbered_step(out0, s->step) : out0;
    stats_path = steps.size() > 1 ? numbered_step(stats0, s->step) : stats0;
    classify = steps.size() > 1 ? numbered_step(classify0, s->step) : classify0;
    const int rc = render();
    if (rc != kExitOk && rc != kExitFailure) return rc;  // an error stops; a slow view is reported and goes on
    worst = std::max(worst, rc);
    if (!quiet && !json && steps.size() > 1)
      std::fprintf(stderr, "step %lld: %s\n", (long long)s->step, output.c_str());
  }
  return worst;
}
