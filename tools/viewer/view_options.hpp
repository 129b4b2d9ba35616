// brick-view's command line: described (the options as typed), then resolved
// into what one run does — compare two images, render the reference, or render
// ray-guided — with every option checked before the volume is opened.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "camera.hpp"
#include "cli_options.hpp"
#include "raycaster.hpp"
#include "render_cli.hpp"
#include "render_session.hpp"
#include "volume_setup.hpp"

namespace brickview {

// What a run writes (and the images it compares with).
struct ViewOutputs {
  std::string image;  // -o: the converged image, numbered per view
  std::string progress_dir, classify, stats;
  std::vector<std::string> compare;  // kCompareFiles: A and B; else at most the image to compare with
  std::string print_tf;              // kPrintTf: a preset's name, or "all"
};

// The command line as given.
struct ViewArgs {
  std::string input;
  ViewOutputs out;
  CameraSpec camera;  // azimuth, elevation, distance, zoom, fov (size comes from render)
  double zoom_to = 0;
  unsigned frames = 1;
  std::optional<std::int64_t> step;  // with a series manifest: only step K
  RenderArgs render;
  std::string range, mode = "dvr", strategy = "greedy", policy = "frame-aware";
  std::optional<double> iso;
  bool shading = false, reference = false;
  double rate = 1, lod_bias = 0, ert = 0.99;
  unsigned component = 0, max_frames = 500;
  std::size_t missing_capacity = 16384;
  std::string serve_brick, cache = "512MiB";
  int serve_ghost = -1;
  brickcli::CommonOptions common;
};

void add_view_options(CLI::App& app, ViewArgs& args);

enum class ViewTask { kPrintTf, kCompareFiles, kReference, kGuided };

struct ViewRequest {
  ViewTask task = ViewTask::kGuided;
  std::string input;  // a .brick file, or a series manifest (spec/SERIES.md)
  // With a series manifest: only this step (default: every step, one image each).
  std::optional<std::int64_t> step;
  ViewOutputs out;
  std::vector<CameraSpec> views;
  std::string tf;
  std::optional<std::pair<double, double>> range;  // stored values the normalized transfer function spans
  std::optional<double> iso;                       // physical units; default: mid-range
  RenderSettings settings;                         // iso is set once the volume is open
  SessionOptions session;
  VolumeOpenOptions volume;
  brickcli::CommonOptions common;
};

// Errors: kInvalidArgument naming the option and what it wants.
brickfmt::Result<ViewRequest> resolve_request(const ViewArgs& args);

}  // namespace brickview
