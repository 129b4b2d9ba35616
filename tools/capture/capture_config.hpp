// BRICK_CAPTURE: what the interposer captures and how it builds it.
//   BRICK_CAPTURE='pattern=out_*.raw;dims=256,256,256;type=f32[;offset=0][;brick=...;codec=...]'
// Capture keys are parsed here; every other key is a streaming-writer option
// (brickfmt/stream.h: brick, ghost, codec, ..., memory, threads, queue) and goes to the
// library's own parser unchanged, so values mean exactly what they mean to brick-convert.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"

namespace brickcapture {

struct CaptureConfig {
  std::string pattern;            // glob (fnmatch); no '/': matched against the file's name
  brickfmt::Vec3u dims{0, 0, 0};  // required
  brickfmt::VoxelType type = brickfmt::VoxelType::kU8;
  bool type_set = false;  // required
  std::uint32_t components = 1;
  brickfmt::Vec3d spacing{1, 1, 1};
  brickfmt::Vec3d origin{0, 0, 0};
  std::uint64_t offset = 0;  // header bytes before the voxels (brick-convert --offset)
  bool passthrough = true;   // also write the raw file (a tee); false: only the .brick
  std::string dir;           // where the .brick files go (default: beside each raw file)
  std::string series;        // the manifest (default: DIR/<pattern's prefix>.series.json)
  std::string log;           // append messages here (default: stderr)
  // Out-of-order bytes held until contiguous. Unset: 64 MiB with passthrough=0 (held in
  // memory), no limit with the tee (only their ranges are held: the bytes are in the file).
  std::optional<std::uint64_t> reorder;
  std::uint64_t reorder_limit() const {
    return reorder ? *reorder : passthrough ? ~std::uint64_t{0} : std::uint64_t{64} << 20;
  }
  bool verbose = false;  // one line per captured file, and a summary at exit
  // Streaming-writer options, in order (threads=1 unless given: one helper thread).
  std::vector<std::pair<std::string, std::string>> stream_options;

  std::uint64_t volume_bytes() const { return brickfmt::product(dims) * brickfmt::voxel_type_size(type) * components; }
  // "key=value;..." for brickfmt_stream_options_parse.
  std::string stream_option_list() const;
};

// Errors: kInvalidArgument naming the key (pattern, dims, type missing or malformed).
brickfmt::Result<CaptureConfig> parse_capture_config(const std::string& text);

// Does `path` (as the program named it, with `cwd` for relative names) match?
bool matches_pattern(const CaptureConfig& config, const std::string& path, const std::string& cwd);

// The step index a file's name gives: the last run of digits in its name (without
// extension), or -1 when it has none.
std::int64_t step_index_from_name(const std::string& path);

// Where the step file of a raw file goes: DIR (or its own directory) / stem + ".brick".
std::string brick_path_for(const CaptureConfig& config, const std::string& raw_path);

// The default manifest: the pattern's name up to its first wildcard, trailing '_', '-',
// '.' dropped, + ".series.json" ("capture.series.json" when nothing is left), in DIR or
// `first_raw_dir`.
std::string default_series_path(const CaptureConfig& config, const std::string& first_raw_dir);

}  // namespace brickcapture
