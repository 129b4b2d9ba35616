// The rendering options brick-view and brick-bench share, spelled and checked
// in one place: --size, --tf, --pool and --steady-frames.
//
//   brickview::RenderArgs render;           // defaults: 1920x1080, grey, 1GiB, 0
//   brickview::add_render_options(app, render);
//   ...parse...
//   BRICKFMT_ASSIGN_OR_RETURN(brickview::RenderBasics b, brickview::resolve_render_args(render));
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "brickfmt/status.hpp"

namespace brickview {

// As given. A tool may change a default before add_render_options (the help says it).
struct RenderArgs {
  std::string size = "1920x1080";
  std::string tf = "grey";
  std::string pool = "1GiB";
  std::uint32_t steady_frames = 0;
};

void add_render_options(CLI::App& app, RenderArgs& args);

struct RenderBasics {
  std::uint32_t width = 0, height = 0;
  std::string tf;  // a preset name or a file (checked when the volume is open)
  std::uint64_t pool_bytes = 0;
  std::uint32_t steady_frames = 0;
};

// "WxH", each 1..16384 and at most 64 Mpixels (the renderer holds a ray per pixel).
// Errors: kInvalidArgument naming the option.
brickfmt::Result<RenderBasics> resolve_render_args(const RenderArgs& args);

}  // namespace brickview
