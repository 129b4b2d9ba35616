#include "render_cli.hpp"

#include <cstdio>

#include "cli_options.hpp"

namespace brickview {

void add_render_options(CLI::App& app, RenderArgs& a) {
  app.add_option("--size", a.size, "render size WxH (default " + a.size + ")");
  app.add_option("--tf", a.tf, "transfer function: preset or file (default " + a.tf + ")");
  app.add_option("--pool", a.pool, "the renderer's brick pool budget (default " + a.pool + ")");
  app.add_option("--steady-frames", a.steady_frames,
                 "after each view converges, time this many re-renders with its bricks resident (default " +
                     std::to_string(a.steady_frames) + ")");
}

brickfmt::Result<RenderBasics> resolve_render_args(const RenderArgs& a) {
  RenderBasics b;
  unsigned w = 0, h = 0;
  char x = 0;
  int used = 0;
  if (std::sscanf(a.size.c_str(), "%u%c%u%n", &w, &x, &h, &used) != 3 || used != int(a.size.size()) ||
      (x != 'x' && x != 'X') || w == 0 || h == 0 || w > 16384 || h > 16384 ||
      std::uint64_t{w} * h > (std::uint64_t{1} << 26))
    return brickfmt::invalid_argument("--size must be WxH, each 1..16384 and at most 64 Mpixels, got '" + a.size + "'");
  b.width = w;
  b.height = h;
  b.tf = a.tf;
  BRICKFMT_ASSIGN_OR_RETURN(b.pool_bytes, brickcli::parse_size_option("--pool", a.pool));
  b.steady_frames = a.steady_frames;
  return b;
}

}  // namespace brickview
