// The rendering options brick-view and brick-bench share, spelled and checked
// in one place: --size, --tf, --pool and --steady-frames.
//
//   brickview::RenderArgs render;           // defaults: 1920x1080, grey, 1GiB, 0 steady frames
//   brickview::add_render_options(app, render);
//   ...parse...
//   BRICKFMT_ASSIGN_OR_RETURN(brickview::RenderBasics b, brickview::resolve_render_args(render));
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>

#include "brickfmt/status.hpp"

namespace brickview {

// The defaults of the two options whose default differs between the tools (and
// brick-bench's --quick). The help shows them.
struct RenderDefaults {
  const char* size = "1920x1080";
  std::uint32_t steady_frames = 0;
};

// As given; nullopt: not given (the default applies).
struct RenderArgs {
  std::optional<std::string> size;
  std::string tf = "grey";
  std::string pool = "1GiB";
  std::optional<std::uint32_t> steady_frames;
};

void add_render_options(CLI::App& app, RenderArgs& args, const RenderDefaults& defaults = {});

struct RenderBasics {
  std::uint32_t width = 0, height = 0;
  std::string tf;  // a preset name or a file (checked when the volume is open)
  std::uint64_t pool_bytes = 0;
  std::uint32_t steady_frames = 0;
};

// --size is WxH, each 1..16384 and at most 64 Mpixels (the renderer holds a ray
// per pixel). Errors: kInvalidArgument naming the option.
brickfmt::Result<RenderBasics> resolve_render_args(const RenderArgs& args, const RenderDefaults& defaults = {});

}  // namespace brickview
