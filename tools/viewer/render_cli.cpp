#include "render_cli.hpp"

#include <cstdio>

#include "cli_options.hpp"

namespace brickview {

void add_render_options(CLI::App& app, RenderArgs& a, const RenderDefaults& d) {
  app.add_option("--size", a.size, std::string("render size WxH (default ") + d.size + ")");
  app.add_option("--tf", a.tf, "transfer function: preset or file (default " + a.tf + ")");
  app.add_option("--pool", a.pool, "the renderer's brick pool budget (default " + a.pool + ")");
  app.add_option("--steady-frames", a.steady_frames,
                 "after each view converges, time this many re-renders with its bricks resident (default " +
                     std::to_string(d.steady_frames) + ")");
}

brickfmt::Result<RenderBasics> resolve_render_args(const RenderArgs& a, const RenderDefaults& d) {
  RenderBasics b;
  const std::string size = a.size.value_or(d.size);
  unsigned w = 0, h = 0;
  char x = 0;
  int used = 0;
  if (std::sscanf(size.c_str(), "%u%c%u%n", &w, &x, &h, &used) != 3 || used != int(size.size()) ||
      (x != 'x' && x != 'X') || w == 0 || h == 0 || w > 16384 || h > 16384 ||
      std::uint64_t{w} * h > (std::uint64_t{1} << 26))
    return brickfmt::invalid_argument("--size must be WxH, each 1..16384 and at most 64 Mpixels, got '" + size + "'");
  b.width = w;
  b.height = h;
  b.tf = a.tf;
  BRICKFMT_ASSIGN_OR_RETURN(b.pool_bytes, brickcli::parse_size_option("--pool", a.pool));
  b.steady_frames = a.steady_frames.value_or(d.steady_frames);
  return b;
}

}  // namespace brickview
