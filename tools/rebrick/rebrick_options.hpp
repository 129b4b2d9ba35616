// brick-rebrick's command line: described (the options as typed), resolved
// (checked and turned into typed values, before any file is opened), then
// merged with the input file's own settings into the BuildOptions of the run.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "cli_options.hpp"

namespace brickrebrick {

// The command line as given.
struct RebrickArgs {
  std::string input, output;
  std::string brick, codec, shuffle = "auto", layout, filter, sub_brick_stats = "keep";
  int ghost = -1;  // -1: the input's
  std::uint64_t seed = 0;
  bool fsync = false;
  brickcli::CommonOptions common;
};

void add_rebrick_options(CLI::App& app, RebrickArgs& args);

// --sub-brick-stats: the input's shapes that still fit, none, or the shapes listed.
struct SubBrickStatsRequest {
  bool keep = true;
  std::vector<std::pair<std::uint64_t, std::optional<std::uint32_t>>> sizes;  // (inner, ghost or the run's)
};

// Every option checked; nullopt where the input's setting is kept.
struct RebrickRequest {
  std::string input, output;
  std::optional<brickfmt::Vec3u> brick_inner;
  std::optional<std::uint32_t> ghost;
  std::optional<brickfmt::CodecSpec> codec;
  brickfmt::ShuffleMode shuffle = brickfmt::ShuffleMode::kAuto;
  std::string shuffle_text;  // as given, for the metadata
  std::optional<brickfmt::Layout> layout;
  std::uint64_t seed = 0;
  std::optional<brickfmt::DownsampleFilter> filter;
  SubBrickStatsRequest sub_brick_stats;
  std::optional<std::uint64_t> memory_budget;  // the whole run's (common.memory, parsed)
  bool fsync = false;
  brickcli::CommonOptions common;
};

// Errors: kInvalidArgument naming the option and what it wants.
brickfmt::Result<RebrickRequest> resolve_request(const RebrickArgs& args);

// The build's options: the request over the input file's settings, with the
// converter metadata; memory budget and progress are the run's to set.
brickfmt::BuildOptions build_options_for(const RebrickRequest& request, const brickfmt::Reader& input);

}  // namespace brickrebrick
