#include "stream/stream_settings.hpp"

#include <algorithm>

#include "brickfmt/value_text.hpp"
#include "brickfmt/version.hpp"

namespace brickfmt::detail {
namespace {

Status bad(std::string_view key, std::string_view value, const std::string& want) {
  return invalid_argument("stream option " + std::string(key) + "='" + std::string(value) + "': " + want);
}

// brick-convert's --sub-brick-stats: none (no tables), auto (unset: the library's rule,
// resolve_build_options), or sizes like 16,32 or 16:2 (the ghost defaults to the file's).
Result<std::optional<std::vector<SubBrickShape>>> sub_brick_shapes(const StreamSettings& s) {
  if (s.sub_brick_stats == "auto") return std::optional<std::vector<SubBrickShape>>();
  std::vector<SubBrickShape> shapes;
  if (s.sub_brick_stats == "none") return std::optional(shapes);
  std::string list = s.sub_brick_stats + ",";
  for (std::size_t start = 0, comma; (comma = list.find(',', start)) != std::string::npos; start = comma + 1) {
    const std::string item = list.substr(start, comma - start);
    const std::size_t colon = item.find(':');
    auto n = parse_decimal(item.substr(0, colon), 4096);
    auto g =
        colon == std::string::npos ? std::optional<std::uint64_t>(s.ghost) : parse_decimal(item.substr(colon + 1), 4);
    if (!n || *n == 0 || !g) {
      return bad("sub-brick-stats", s.sub_brick_stats, "want none, auto or sizes like 16,32 or 16:2");
    }
    shapes.push_back({{*n, *n, *n}, static_cast<std::uint32_t>(*g)});
  }
  return std::optional(shapes);
}

}  // namespace

Status set_stream_setting(StreamSettings& s, std::string_view key, std::string_view value) {
  auto number = [&](std::uint64_t max) -> Result<std::uint64_t> {
    auto v = parse_decimal(value, max);
    if (!v) return bad(key, value, "want a whole number 0.." + std::to_string(max));
    return *v;
  };
  auto size = [&](bool zero_ok) -> Result<std::uint64_t> {
    auto v = parse_byte_size(value);
    if (!v || (!zero_ok && *v == 0)) return bad(key, value, "want a size such as 512MiB or 2GiB");
    return *v;
  };
  if (key == "brick") {
    if (!parse_vec3u_text(value, true)) return bad(key, value, "want N or X,Y,Z");
    s.brick = value;
  } else if (key == "ghost") {
    BRICKFMT_ASSIGN_OR_RETURN(std::uint64_t v, number(0xffffffffu));
    s.ghost = static_cast<std::uint32_t>(v);
  } else if (key == "codec") {
    BRICKFMT_RETURN_IF_ERROR(parse_codec_spec(value).status().with_context("stream option codec: "));
    s.codec = value;
  } else if (key == "shuffle") {
    if (!parse_shuffle_mode(value)) return bad(key, value, "want auto, on or off");
    s.shuffle = value;
  } else if (key == "quantize") {
    BRICKFMT_ASSIGN_OR_RETURN(std::uint64_t v, number(0xffffffffu));
    s.quantize = static_cast<std::uint32_t>(v);
  } else if (key == "layout") {
    if (!parse_layout(value)) return bad(key, value, "want scanline, morton, hilbert or random");
    s.layout = value;
  } else if (key == "seed") {
    BRICKFMT_ASSIGN_OR_RETURN(s.seed, number(~std::uint64_t{0}));
  } else if (key == "filter") {
    if (!parse_downsample_filter(value)) return bad(key, value, "want mean, median, min, max, mode or nearest");
    s.filter = value;
  } else if (key == "sub-brick-stats") {
    s.sub_brick_stats = value;
    BRICKFMT_RETURN_IF_ERROR(sub_brick_shapes(s).status());  // the list's syntax now; the shapes at open
  } else if (key == "memory") {
    BRICKFMT_ASSIGN_OR_RETURN(s.memory, size(false));
  } else if (key == "threads") {
    BRICKFMT_ASSIGN_OR_RETURN(std::uint64_t v, number(4096));
    s.threads = static_cast<unsigned>(v);
  } else if (key == "fsync") {
    if (value != "0" && value != "1") return bad(key, value, "want 0 or 1");
    s.fsync = value == "1";
  } else if (key == "queue") {
    BRICKFMT_ASSIGN_OR_RETURN(s.queue, size(false));
  } else if (key == "manifest") {
    if (value.empty()) return bad(key, value, "want a path, or none");
    s.manifest = std::string(value);
  } else if (key == "writer") {
    if (value.empty() || value.size() > 256) return bad(key, value, "want a program name, up to 256 characters");
    s.writer = value;
  } else {
    return invalid_argument("unknown stream option '" + std::string(key) +
                            "' (brick, ghost, codec, shuffle, quantize, layout, seed, filter, sub-brick-stats, "
                            "memory, threads, fsync, queue, manifest, writer)");
  }
  return Status::ok();
}

Status parse_stream_settings(StreamSettings& s, std::string_view list) {
  BRICKFMT_ASSIGN_OR_RETURN(auto items, parse_key_value_list(list, "stream options"));
  for (const auto& [key, value] : items) BRICKFMT_RETURN_IF_ERROR(set_stream_setting(s, key, value));
  return Status::ok();
}

Result<BuildOptions> to_build_options(const StreamSettings& s) {
  BuildOptions opt;
  opt.brick_inner = *parse_vec3u_text(s.brick, true);
  opt.ghost = s.ghost;
  BRICKFMT_ASSIGN_OR_RETURN(const CodecSpec codec, parse_codec_spec(s.codec));
  opt.chain = make_codec_chain(codec, *parse_shuffle_mode(s.shuffle), s.quantize);
  opt.layout = *parse_layout(s.layout);
  opt.layout_seed = s.seed;
  opt.downsample = *parse_downsample_filter(s.filter);
  opt.memory_budget = s.memory;
  opt.threads = s.threads;
  opt.fsync = s.fsync;
  BRICKFMT_ASSIGN_OR_RETURN(opt.sub_brick_stats, sub_brick_shapes(s));
  // brick-convert's provenance, entry for entry (tools/converter: "the settings, not the command line").
  opt.extra_metadata = {{"converter", std::string("brick-convert ") + library_version()},
                        {"converter_settings", "brick=" + s.brick + " ghost=" + std::to_string(s.ghost) +
                                                   " codec=" + to_string(opt.chain.codec) + " shuffle=" + s.shuffle +
                                                   " layout=" + s.layout + " filter=" + s.filter +
                                                   (s.quantize ? " quantize=" + std::to_string(s.quantize) : "")},
                        // The raw importer's one withheld field (its file name), recorded as a count (spec §12).
                        {"withheld_metadata", "1"}};
  return opt;
}

Metadata raw_dump_metadata() { return {{"source_format", "raw"}, {"original_byte_order", "little"}}; }

}  // namespace brickfmt::detail
