#include "rebrick_options.hpp"

#include "brickfmt/version.hpp"
#include "cli_common.hpp"
#include "enum_names.hpp"

namespace brickrebrick {
namespace {

using brickfmt::invalid_argument;

constexpr brickcli::EnumName<brickfmt::ShuffleMode> kShuffleNames[] = {
    {brickfmt::ShuffleMode::kAuto, "auto"}, {brickfmt::ShuffleMode::kOn, "on"}, {brickfmt::ShuffleMode::kOff, "off"}};

bool is_digits(const std::string& s, std::size_t max_size) {
  return s.size() <= max_size && s.find_first_not_of("0123456789") == std::string::npos;
}

// "keep", "none", or "16,32" / "16:2" items.
brickfmt::Result<SubBrickStatsRequest> parse_sub_brick_stats(const std::string& text) {
  SubBrickStatsRequest r;
  if (text == "keep") return r;
  r.keep = false;
  if (text == "none") return r;
  const std::string list = text + ",";
  for (std::size_t start = 0, comma; (comma = list.find(',', start)) != std::string::npos; start = comma + 1) {
    const std::string item = list.substr(start, comma - start);
    const std::size_t colon = item.find(':');
    const std::string size = item.substr(0, colon), g = colon == std::string::npos ? "" : item.substr(colon + 1);
    if (size.empty() || !is_digits(size, 6) || !is_digits(g, 1))
      return invalid_argument("--sub-brick-stats wants keep, none or sizes like 16,32 or 16:2");
    r.sizes.push_back({std::stoull(size), g.empty() ? std::nullopt : std::optional(std::uint32_t(std::stoul(g)))});
  }
  return r;
}

// The codec, shuffle and downsampling filter: what a brick's bytes go through.
brickfmt::Status resolve_encoding(const RebrickArgs& a, RebrickRequest* r) {
  if (!a.codec.empty()) {
    BRICKFMT_ASSIGN_OR_RETURN(r->codec, brickfmt::parse_codec_spec(a.codec));
  }
  const auto shuffle = brickcli::parse_name(kShuffleNames, a.shuffle);
  if (!shuffle) return invalid_argument("--shuffle must be " + brickcli::choices_text(kShuffleNames));
  r->shuffle = *shuffle;
  r->shuffle_text = a.shuffle;
  if (!a.filter.empty()) {
    r->filter = brickfmt::parse_downsample_filter(a.filter);
    if (!r->filter) return invalid_argument("--filter must be mean, median, min, max, mode or nearest");
  }
  return brickfmt::Status::ok();
}

// The codec, shuffle and filter of the new file: the request's, else the input's. A
// lossy input is rewritten exactly (lz4) unless --codec says otherwise: coding its
// decoded values lossily again would add a second error that the new file could not
// record against the original.
void apply_encoding(const RebrickRequest& r, const brickfmt::FileDescription& d, brickfmt::BuildOptions* opt) {
  brickfmt::CodecSpec codec = d.codec;
  if (d.lossy && brickfmt::codec_is_lossy(d.codec.id)) codec = brickfmt::CodecSpec{brickfmt::CodecId::kLz4, 0};
  if (r.codec) codec = *r.codec;
  opt->chain = brickfmt::make_codec_chain(codec, r.shuffle);
  opt->downsample = r.filter.value_or(d.downsample);
}

std::vector<brickfmt::SubBrickShape> sub_brick_shapes(const RebrickRequest& r, const brickfmt::Reader& input,
                                                      const brickfmt::BuildOptions& opt) {
  std::vector<brickfmt::SubBrickShape> shapes;
  if (r.sub_brick_stats.keep) {
    for (const auto& t : input.sub_brick_stats())
      if (t.inner[0] <= opt.brick_inner[0] && t.inner[1] <= opt.brick_inner[1] && t.inner[2] <= opt.brick_inner[2])
        shapes.push_back({t.inner, t.ghost});
  }
  for (const auto& [n, g] : r.sub_brick_stats.sizes) shapes.push_back({{n, n, n}, g.value_or(opt.ghost)});
  return shapes;
}

std::string settings_text(const RebrickRequest& r, const brickfmt::BuildOptions& opt) {
  return "brick=" + std::to_string(opt.brick_inner[0]) + "," + std::to_string(opt.brick_inner[1]) + "," +
         std::to_string(opt.brick_inner[2]) + " ghost=" + std::to_string(opt.ghost) +
         " codec=" + brickfmt::to_string(opt.chain.codec) + " shuffle=" + r.shuffle_text +
         " layout=" + brickfmt::layout_name(opt.layout) + " filter=" + brickfmt::downsample_filter_name(opt.downsample);
}

}  // namespace

void add_rebrick_options(CLI::App& app, RebrickArgs& a) {
  app.add_option("input", a.input, "input .brick file")->required();
  app.add_option("-o,--output", a.output, "output .brick file (written atomically)")->required();
  app.add_option("--brick", a.brick, "inner brick size: N or X,Y,Z (default: the input's)");
  app.add_option("--ghost", a.ghost, "ghost voxels, 0..4 (default: the input's)");
  app.add_option(
      "--codec", a.codec,
      "none | lz4 | lz4hc[:L] | zstd[:L] | bzip2[:L] | zfp:accuracy=TOL (default: the input's; lz4 for a zfp input)");
  app.add_option("--shuffle", a.shuffle, "auto|on|off (default auto)");
  app.add_option("--layout", a.layout, "scanline|morton|hilbert|random (default: the input's)");
  app.add_option("--seed", a.seed, "seed for --layout random");
  app.add_option("--filter", a.filter, "mean|median|min|max|mode|nearest (default: the input's)");
  app.add_option("--sub-brick-stats", a.sub_brick_stats,
                 "keep (the input's shapes that still fit), none, or sizes like 16,32 or 16:2");
  app.add_flag("--fsync", a.fsync, "fsync the file before renaming it into place");
  brickcli::add_common_options(app, a.common,
                               {.memory = "memory budget for the whole run (default: min(2 GiB, RAM/4))"});
}

brickfmt::Result<RebrickRequest> resolve_request(const RebrickArgs& a) {
  RebrickRequest r;
  r.input = a.input;
  r.output = a.output;
  if (!a.brick.empty()) {
    r.brick_inner = brickcli::parse_vec3u(a.brick, true);
    if (!r.brick_inner) return invalid_argument("--brick must be N or X,Y,Z, got '" + a.brick + "'");
  }
  if (a.ghost >= 0) r.ghost = static_cast<std::uint32_t>(a.ghost);
  BRICKFMT_RETURN_IF_ERROR(resolve_encoding(a, &r));
  if (!a.layout.empty()) {
    r.layout = brickfmt::parse_layout(a.layout);
    if (!r.layout) return invalid_argument("--layout must be scanline, morton, hilbert or random");
  }
  r.seed = a.seed;
  BRICKFMT_ASSIGN_OR_RETURN(r.sub_brick_stats, parse_sub_brick_stats(a.sub_brick_stats));
  if (!a.common.memory.empty()) {
    BRICKFMT_ASSIGN_OR_RETURN(r.memory_budget, brickcli::parse_size_option("--memory", a.common.memory));
  }
  r.fsync = a.fsync;
  r.common = a.common;
  return r;
}

brickfmt::BuildOptions build_options_for(const RebrickRequest& r, const brickfmt::Reader& input) {
  const brickfmt::FileDescription& d = input.description();
  brickfmt::BuildOptions opt;
  opt.brick_inner = r.brick_inner.value_or(d.brick_inner);
  opt.ghost = r.ghost.value_or(d.ghost);
  apply_encoding(r, d, &opt);
  opt.layout = r.layout.value_or(d.layout);
  opt.layout_seed = r.layout ? r.seed : d.layout_seed;
  opt.sub_brick_stats = sub_brick_shapes(r, input, opt);
  opt.threads = r.common.threads;
  opt.fsync = r.fsync;
  opt.extra_metadata = {{"converter", std::string("brick-rebrick ") + brickfmt::library_version()},
                        {"converter_settings", settings_text(r, opt)}};
  return opt;
}

}  // namespace brickrebrick
