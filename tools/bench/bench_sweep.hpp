// The settings brick-bench sweeps: parsed from the comma lists of the command
// line into BuildOptions, as the base setting and one axis varied at a time
// (default) or the full cross product (--full-grid).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "brickfmt/builder.hpp"
#include "brickfmt/status.hpp"

namespace brickbench {

struct Setting {
  std::string name;  // "b64 g1 lz4 hilbert"
  brickfmt::BuildOptions options;
  bool lossy = false;
};

struct SweepLists {
  std::vector<std::uint32_t> bricks;  // cubic inner sizes
  std::vector<brickfmt::CodecSpec> codecs;
  std::vector<std::uint32_t> ghosts;
  std::vector<brickfmt::Layout> layouts;
  bool full_grid = false;
};

std::vector<std::string> split_list(const std::string& text);
// Errors: kInvalidArgument naming the bad item.
brickfmt::Result<SweepLists> parse_sweep(const std::string& bricks, const std::string& codecs,
                                         const std::string& ghosts, const std::string& layouts);
// `common` (threads, memory) with this cubic brick size, codec, ghost and layout, named.
Setting make_setting(const brickfmt::BuildOptions& common, std::uint32_t brick, const brickfmt::CodecSpec& codec,
                     std::uint32_t ghost, brickfmt::Layout layout);
// The base: brick 64, lz4 and ghost 1, each where listed (else the list's first), the first layout.
Setting base_setting(const SweepLists& lists, const brickfmt::BuildOptions& common);
// The base first; then each list's other values with the rest at the base (or every combination).
std::vector<Setting> sweep_settings(const SweepLists& lists, const brickfmt::BuildOptions& common);
std::string setting_name(const brickfmt::BuildOptions& o);

// Lossy items: "zfp:R" (accuracy R × the data range), "quantize:8", "quantize:16";
// each the base setting with that lossy step. Errors: kInvalidArgument naming the item.
brickfmt::Result<std::vector<Setting>> lossy_settings(const std::string& list, const Setting& base, double data_range);

}  // namespace brickbench
