// brick-view: renders a .brick file to PNG on the CPU with the dissertation's
// ray-guided algorithm (ch. 3, Algorithm 1), pages bricks into a fixed pool
// between frames until no ray misses one, and reports what the scene needed.
// --reference renders the brute-force ground truth; --compare measures PSNR.
#include <tbb/global_control.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "atomic_output.hpp"
#include "cli_common.hpp"
#include "image_io.hpp"
#include "render_session.hpp"
#include "series_frames.hpp"
#include "stats_json.hpp"
#include "tool_main.hpp"
#include "view_options.hpp"
#include "volume_setup.hpp"

using namespace brickcli;
using namespace brickview;

namespace {

constexpr const char* kTool = "brick-view";

int fail(const brickfmt::Status& s) { return report_failure(kTool, s); }

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

std::string psnr_text(double db) { return std::isinf(db) ? "inf" : std::to_string(db); }

// "out.png" → "out-003.png" for view 3 of a sequence.
std::string numbered(const std::string& path, std::uint32_t i, std::size_t n) {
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
  std::printf("PSNR %s dB against %s, max channel error %.0f/255\n", psnr_text(d.psnr_db).c_str(), other.c_str(),
              d.max_channel_error);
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
    print_json({{"a", a},
                {"b", b},
                {"psnr_db", std::isinf(d->psnr_db) ? nlohmann::json("inf") : nlohmann::json(d->psnr_db)},
                {"max_channel_error", d->max_channel_error},
                {"mean_abs_error", d->mean_abs_error},
                {"differing_pixels", d->differing_pixels}});
  } else {
    std::printf("PSNR %s dB, max channel error %.0f/255, mean %.4f/255, %llu of %llu pixels differ\n",
                psnr_text(d->psnr_db).c_str(), d->max_channel_error, d->mean_abs_error,
                (unsigned long long)d->differing_pixels, (unsigned long long)ia->width * ia->height);
  }
  return kExitOk;
}

// What a run writes after its last view: the comparison, then the --stats document.
int finish_outputs(const ViewRequest& q, const Image& last, const nlohmann::json& stats) {
  if (!q.out.compare.empty())
    if (auto s = print_comparison(last, q.out.compare[0]); !s) return fail(s);
  if (!q.out.stats.empty())
    if (auto s = write_file_atomically(q.out.stats,
                                       stats.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
        !s)
      return fail(s);
  return kExitOk;
}

// Ground truth: level 0 whole, as float (at most half the machine's memory), every view brute force.
int run_reference(const ViewRequest& q, const OpenedVolume& vol, const TransferFunction& tf) {
  const brickfmt::Reader& reader = *vol.reader;
  std::vector<brickfmt::LevelGeometry> levels;
  for (std::size_t k = 0; k < reader.level_count(); ++k) levels.push_back(reader.level(k));
  const std::uint64_t ram = std::uint64_t(sysconf(_SC_PHYS_PAGES)) * std::uint64_t(sysconf(_SC_PAGE_SIZE));
  auto voxels = brickfmt::read_level_as_float(reader, 0, q.settings.component, ram / 2);
  if (!voxels) return fail(voxels.status());
  ReferenceRenderer ref(reader.description(), levels, std::move(*voxels), tf, q.settings);
  const VolumeScene scene(reader.description(), levels, reader.description().brick_inner, 0, q.settings);
  Image image;
  nlohmann::json jviews = nlohmann::json::array();
  for (std::uint32_t i = 0; i < q.views.size(); ++i) {
    const auto t = std::chrono::steady_clock::now();
    const FrameCounters c = ref.render(make_camera(q.views[i], scene.lo(), scene.hi()), image);
    const double ms = ms_since(t);
    if (!q.out.image.empty())
      if (auto s = write_png(numbered(q.out.image, i, q.views.size()), image); !s) return fail(s);
    jviews.push_back({{"view", i}, {"ms", ms}, {"rays", c.rays}, {"samples", c.samples}});
    if (!q.common.quiet && !q.common.json)
      std::fprintf(stderr, "reference view %u: %.0f ms, %llu rays, %llu samples\n", i, ms, (unsigned long long)c.rays,
                   (unsigned long long)c.samples);
    if (interrupted()) return kExitCancelled;
  }
  if (auto rc = finish_outputs(q, image, {{"reference", true}, {"input", q.input}, {"views", jviews}}); rc != kExitOk)
    return rc;
  if (q.common.json) print_json({{"reference", true}, {"views", jviews}});
  return kExitOk;
}

void print_summary(const nlohmann::json& overall, std::size_t views, bool converged, double total_ms) {
  const auto& o = overall;
  std::fprintf(stderr,
               "%zu view(s), %llu frames, %s; %.0f ms. Working set %llu of %llu bricks (%s of %s decoded), "
               "%s read from the file\n",
               views, (unsigned long long)o.at("frames").get<std::uint64_t>(),
               converged ? "converged" : "NOT converged (pool too small or --max-frames reached)", total_ms,
               (unsigned long long)o.at("working_set_bricks").get<std::uint64_t>(),
               (unsigned long long)o.at("dataset_bricks").get<std::uint64_t>(),
               format_bytes(o.at("working_set_bytes").get<std::uint64_t>()).c_str(),
               format_bytes(o.at("dataset_bytes").get<std::uint64_t>()).c_str(),
               format_bytes(o.at("bytes_read").get<std::uint64_t>()).c_str());
}

// Renders every view to convergence; `image` gets the last view's last frame.
brickfmt::Result<std::vector<ViewRecord>> render_views(const ViewRequest& q, RenderSession& session, Image& image) {
  if (!q.out.progress_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(q.out.progress_dir, ec);
    if (ec) return brickfmt::io_error(q.out.progress_dir + ": cannot create the directory: " + ec.message());
  }
  ProgressLine progress(!q.common.quiet && !q.common.json);
  std::vector<ViewRecord> records;
  for (std::uint32_t i = 0; i < q.views.size(); ++i) {
    auto on_frame = [&](std::uint32_t f, const Image& img) -> brickfmt::Status {
      if (interrupted()) return brickfmt::cancelled("interrupted");
      progress.update(
          double(i) / q.views.size(), 0,
          "view " + std::to_string(i + 1) + "/" + std::to_string(q.views.size()) + ", frame " + std::to_string(f + 1));
      if (q.out.progress_dir.empty()) return brickfmt::Status::ok();
      char name[64];
      std::snprintf(name, sizeof name, "view%03u-frame%03u.png", i, f);
      return write_png((std::filesystem::path(q.out.progress_dir) / name).string(), img);
    };
    BRICKFMT_ASSIGN_OR_RETURN(ViewRecord view, session.render_view(q.views[i], image, on_frame));
    records.push_back(view);
    if (!q.out.image.empty()) BRICKFMT_RETURN_IF_ERROR(write_png(numbered(q.out.image, i, q.views.size()), image));
  }
  return records;
}

int run_guided(const ViewRequest& q, const OpenedVolume& vol, const TransferFunction& tf) {
  const auto start = std::chrono::steady_clock::now();
  RenderSession session(*vol.source, tf, q.settings, q.session);
  if (auto s = session.init(); !s) return fail(s);
  Image image;
  auto records = render_views(q, session, image);
  if (!records)
    return records.status().code() == brickfmt::ErrorCode::kCancelled ? kExitCancelled : fail(records.status());
  const double total_ms = ms_since(start);
  if (!q.out.classify.empty()) {
    Image classes;
    session.renderer().classify(classes);
    if (auto s = write_png(q.out.classify, classes); !s) return fail(s);
  }
  const nlohmann::json stats = session_stats_json(q.input, vol, q.settings, q.session, session, *records, total_ms);
  if (auto rc = finish_outputs(q, image, stats); rc != kExitOk) return rc;
  const bool converged = std::all_of(records->begin(), records->end(), [](const ViewRecord& v) { return v.converged; });
  if (q.common.json)
    print_json(stats.at("overall"));
  else if (!q.common.quiet)
    print_summary(stats.at("overall"), records->size(), converged, total_ms);
  return converged ? kExitOk : kExitFailure;
}

// The presets as the web viewer's table: one preset's JSON, or every preset by name.
int print_presets(const std::string& which) {
  std::string out;
  for (const std::string& name : tf_preset_list()) {
    if (which != "all" && which != name) continue;
    const std::string spec = tf_spec_json(*tf_preset(name));
    out += which == "all" ? (out.empty() ? "{" : ",") + nlohmann::json(name).dump() + ":" + spec : spec;
  }
  if (out.empty()) return fail(tf_preset(which).status());
  std::cout << out << (which == "all" ? "}" : "") << "\n";
  return kExitOk;
}

// One volume: open it, make the transfer function, place the iso value, render.
int run_volume(ViewRequest q) {
  auto vol = open_volume(q.volume);
  if (!vol) return fail(vol.status());
  auto tf = make_transfer_function(**vol, q.tf, q.range);
  if (!tf) return fail(tf.status());
  const OpenedVolume& v = **vol;
  const double physical_iso = q.iso ? *q.iso : (v.lo + v.hi) / 2 * v.slope + v.intercept;
  q.settings.iso = (physical_iso - v.intercept) / v.slope;
  install_interrupt_handler();
  return q.task == ViewTask::kReference ? run_reference(q, v, *tf) : run_guided(q, v, *tf);
}

// A series manifest (spec/SERIES.md): --step K renders that step's file; otherwise every
// step, one image (and stats, classification) per step numbered by its index, all with
// one value range so that the frames compare.
int run_series(const ViewRequest& q) {
  auto series = brickfmt::read_series_manifest(q.input);
  if (!series) return fail(series.status());
  std::vector<const brickfmt::SeriesStep*> steps;
  if (auto s = select_steps(*series, q.step, static_cast<unsigned>(q.views.size()), &steps); !s) return fail(s);
  const bool many = steps.size() > 1;
  std::optional<std::pair<double, double>> range = q.range;
  if (many && !range) {
    auto r = series_value_range(*series, steps, q.volume.component);
    if (!r) return fail(r.status());
    range = *r;
  }
  int worst = kExitOk;
  for (const brickfmt::SeriesStep* s : steps) {
    ViewRequest one = step_request(q, *series, *s, many);
    one.range = range;
    const std::string image = one.out.image;
    const int rc = run_volume(std::move(one));
    if (rc != kExitOk && rc != kExitFailure) return rc;  // an error stops; a slow view is reported and goes on
    worst = std::max(worst, rc);
    if (!q.common.quiet && !q.common.json && many)
      std::fprintf(stderr, "step %lld: %s\n", (long long)s->step, image.c_str());
  }
  return worst;
}

int run(ViewRequest q) {
  if (q.task == ViewTask::kPrintTf) return print_presets(q.out.print_tf);
  if (q.task == ViewTask::kCompareFiles) return compare_files(q.out.compare[0], q.out.compare[1], q.common.json);
  std::optional<tbb::global_control> threads_control;
  if (q.common.threads > 0) threads_control.emplace(tbb::global_control::max_allowed_parallelism, q.common.threads);
  if (brickfmt::is_series_manifest(q.input)) return run_series(q);
  if (q.step)
    return fail(brickfmt::invalid_argument("--step needs a series manifest (spec/SERIES.md), not a single file"));
  return run_volume(std::move(q));
}

int run_command_line(const ViewArgs& args) {
  auto request = resolve_request(args);
  if (!request) return fail(request.status());
  return run(std::move(*request));
}

}  // namespace

int main(int argc, char** argv) {
  return tool_main<ViewArgs>(
      argc, argv,
      "brick-view: render a .brick file to PNG with the ray-guided CPU renderer (or the brute-force reference).",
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
          "Opacity is per level-0 voxel and corrected for the sampling rate.\n\n",
      add_view_options, run_command_line);
}
