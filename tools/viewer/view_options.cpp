#include "view_options.hpp"

#include <algorithm>
#include <cmath>

#include "cli_common.hpp"
#include "render_names.hpp"

namespace brickview {
namespace {

using brickfmt::invalid_argument;
using brickfmt::Status;

void add_camera_options(CLI::App& app, ViewArgs& a) {
  app.add_option("--azimuth", a.camera.azimuth_deg, "degrees (default 30)");
  app.add_option("--elevation", a.camera.elevation_deg, "degrees (default 20)");
  app.add_option("--distance", a.camera.distance, "camera distance in bounding-sphere radii (default: fit)");
  app.add_option("--zoom", a.camera.zoom, "divides the distance (default 1)");
  app.add_option("--zoom-to", a.zoom_to, "with --frames: zoom of the last view (a zoom-in sequence)");
  app.add_option("--fov", a.camera.fov_deg, "vertical field of view, degrees (default 30)");
  app.add_option("--frames", a.frames, "views in a full turn of azimuth (default 1); with a series: one per step");
  app.add_option("--step", a.step, "K: with a series manifest, render only step K (default: every step)");
}

void add_sampling_options(CLI::App& app, ViewArgs& a) {
  app.add_option("--range", a.range,
                 "LO,HI: stored values the normalized transfer function spans (default: the data's)");
  app.add_option("--mode", a.mode, "dvr | mip | iso (default dvr)");
  app.add_option("--iso", a.iso, "isosurface value, physical units (default: mid-range)");
  app.add_flag("--shading", a.shading, "gradient (Phong) shading; use ghost >= 2 for seam-free gradients");
  app.add_option("--rate", a.rate, "samples per voxel of the level sampled (default 1)");
  app.add_option("--lod-bias", a.lod_bias, "levels of detail: > 0 coarser and faster, < 0 finer (default 0)");
  app.add_option("--ert", a.ert, "early ray termination opacity (default 0.99)");
  app.add_option("--component", a.component, "which component to render (default 0)");
}

void add_paging_options(CLI::App& app, ViewArgs& a) {
  app.add_option("--strategy", a.strategy, "greedy | global brick requests (default greedy)");
  app.add_option("--policy", a.policy, "frame-aware | lru pool eviction (default frame-aware)");
  app.add_option("--missing-capacity", a.missing_capacity, "entries of the missing-brick set (default 16384)");
  app.add_option("--max-frames", a.max_frames, "frames per view before giving up (default 500)");
  app.add_option("--serve-brick", a.serve_brick, "serve bricks of this inner size through the rebricker (N or X,Y,Z)");
  app.add_option("--serve-ghost", a.serve_ghost, "ghost of the served bricks (default: the file's)");
  app.add_option("--cache", a.cache, "the rebricker's cache of stored bricks (default 512MiB)");
}

void add_output_options(CLI::App& app, ViewArgs& a) {
  app.add_option("--progress-frames", a.out.progress_dir, "write every intermediate frame into this directory");
  app.add_option("--classify", a.out.classify,
                 "PNG: each pixel by what its ray met (blue skipped, green saturated, red dense)");
  app.add_option("--stats", a.out.stats, "JSON: per-frame and overall numbers");
  app.add_option("--print-tf", a.out.print_tf,
                 "print a preset (or 'all': every preset, by name) as JSON and exit (the web viewer's table)");
  app.add_flag("--reference", a.reference, "render the brute-force level-0 ground truth instead");
  app.add_option("--compare", a.out.compare, "A.png [B.png]: PSNR of the rendered image against A, or of A against B")
      ->expected(1, 2);
}

// What one run does, from the inputs and outputs named.
brickfmt::Result<ViewTask> task_of(const ViewArgs& a) {
  const ViewOutputs& o = a.out;
  if (!o.print_tf.empty()) return ViewTask::kPrintTf;
  if (a.input.empty()) {
    if (o.compare.size() == 2) return ViewTask::kCompareFiles;
    return invalid_argument("give a .brick file to render (or --compare A.png B.png)");
  }
  if (o.image.empty() && o.stats.empty() && o.classify.empty() && o.compare.empty())
    return invalid_argument("nothing to write: give -o image.png (or --stats, --classify, --compare)");
  if (o.compare.size() == 2) return invalid_argument("--compare with two images takes no input file");
  return a.reference ? ViewTask::kReference : ViewTask::kGuided;
}

Status resolve_settings(const ViewArgs& a, RenderSettings* rs) {
  const auto mode = brickcli::parse_name(kRenderModeNames, a.mode);
  if (!mode) return invalid_argument("--mode must be " + brickcli::choices_text(kRenderModeNames));
  if (!(a.rate > 0 && a.rate <= 64)) return invalid_argument("--rate must be in (0, 64]");
  if (!(std::abs(a.lod_bias) <= 64)) return invalid_argument("--lod-bias must be within ±64");
  if (!(a.ert > 0 && a.ert <= 1)) return invalid_argument("--ert must be in (0, 1]");
  rs->mode = *mode;
  rs->shading = a.shading || *mode == RenderMode::kIso;
  rs->rate = a.rate;
  rs->lod_bias = a.lod_bias;
  rs->early_termination = a.ert;
  rs->component = a.component;
  return Status::ok();
}

Status resolve_session(const ViewArgs& a, const RenderBasics& basics, SessionOptions* so) {
  const auto strategy = brickcli::parse_name(kRequestStrategyNames, a.strategy);
  if (!strategy) return invalid_argument("--strategy must be " + brickcli::choices_text(kRequestStrategyNames));
  const auto policy = brickcli::parse_name(kCachePolicyNames, a.policy);
  if (!policy) return invalid_argument("--policy must be " + brickcli::choices_text(kCachePolicyNames));
  so->strategy = *strategy;
  so->policy = *policy;
  so->pool_bytes = basics.pool_bytes;
  so->missing_capacity = a.missing_capacity;
  so->max_frames = std::max(1u, a.max_frames);
  so->steady_frames = basics.steady_frames;
  return Status::ok();
}

brickfmt::Result<std::vector<CameraSpec>> resolve_views(const ViewArgs& a, const RenderBasics& basics) {
  CameraSpec cam = a.camera;
  if (!(cam.fov_deg > 0 && cam.fov_deg < 180)) return invalid_argument("--fov must be in (0, 180)");
  if (!(cam.zoom > 0) || !(cam.distance >= 0) || !(a.zoom_to >= 0))
    return invalid_argument("--zoom, --zoom-to and --distance must be positive");
  if (a.frames == 0) return invalid_argument("--frames must be at least 1");
  cam.width = basics.width;
  cam.height = basics.height;
  if (a.zoom_to > 0 && a.frames > 1) return zoom_path(cam, a.zoom_to, a.frames);
  return orbit_path(cam, a.frames);
}

Status resolve_volume(const ViewArgs& a, VolumeOpenOptions* vo) {
  vo->path = a.input;
  vo->component = a.component;
  vo->serve_ghost = a.serve_ghost;
  if (!a.serve_brick.empty()) {
    const auto b = brickcli::parse_vec3u(a.serve_brick, true);
    if (!b) return invalid_argument("--serve-brick must be N or X,Y,Z");
    vo->serve_inner = *b;
  }
  BRICKFMT_ASSIGN_OR_RETURN(vo->cache_bytes, brickcli::parse_size_option("--cache", a.cache));
  return Status::ok();
}

brickfmt::Result<std::optional<std::pair<double, double>>> resolve_range(const std::string& text) {
  if (text.empty()) return std::optional<std::pair<double, double>>();
  const auto r = brickcli::parse_vec3d(text + ",0", false);
  if (!r || !((*r)[1] > (*r)[0])) return invalid_argument("--range must be LO,HI with LO < HI");
  return std::optional(std::pair{(*r)[0], (*r)[1]});
}

}  // namespace

void add_view_options(CLI::App& app, ViewArgs& a) {
  app.add_option("input", a.input, "the .brick file, or a series manifest (spec/SERIES.md)");
  app.add_option("-o,--output", a.out.image, "the converged image (PNG); numbered per view with --frames");
  add_camera_options(app, a);
  add_render_options(app, a.render);
  add_sampling_options(app, a);
  add_paging_options(app, a);
  add_output_options(app, a);
  brickcli::add_common_options(app, a.common, {.json = "print the summary as JSON"});
}

brickfmt::Result<ViewRequest> resolve_request(const ViewArgs& a) {
  ViewRequest r;
  BRICKFMT_ASSIGN_OR_RETURN(r.task, task_of(a));
  r.input = a.input;
  r.step = a.step;
  r.out = a.out;
  r.iso = a.iso;
  r.common = a.common;
  if (r.task == ViewTask::kCompareFiles || r.task == ViewTask::kPrintTf) return r;
  BRICKFMT_RETURN_IF_ERROR(resolve_settings(a, &r.settings));
  BRICKFMT_ASSIGN_OR_RETURN(const RenderBasics basics, resolve_render_args(a.render));
  BRICKFMT_RETURN_IF_ERROR(resolve_session(a, basics, &r.session));
  BRICKFMT_ASSIGN_OR_RETURN(r.views, resolve_views(a, basics));
  BRICKFMT_RETURN_IF_ERROR(resolve_volume(a, &r.volume));
  BRICKFMT_ASSIGN_OR_RETURN(r.range, resolve_range(a.range));
  r.tf = basics.tf;
  return r;
}

}  // namespace brickview
