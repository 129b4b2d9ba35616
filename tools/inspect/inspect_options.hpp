// brick-inspect's command line: described (the options as typed), then
// resolved into one action with every argument checked, before the file is
// opened — so a usage error is reported as one, whatever the file.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>

#include "brickfmt/types.hpp"
#include "cli_options.hpp"

namespace brickinspect {

// The command line as given.
struct InspectArgs {
  std::string path, output, extract_brick, rebrick;
  int extract_level = -1;
  bool bricks = false, verify = false, check_levels = false;
  std::optional<std::int64_t> step;  // with a series manifest: step K's file
  brickcli::CommonOptions common;
};

void add_inspect_options(CLI::App& app, InspectArgs& args);

// What one run does; the first that applies, in this order.
enum class InspectAction { kExtractLevel, kExtractBrick, kVerify, kCheckLevels, kBricks, kDescribe };

// --rebrick INNER[,GHOST]: small bricks served by the runtime rebricker.
struct RebrickSpec {
  std::uint64_t inner = 0;             // per axis, at most the stored size
  std::optional<std::uint32_t> ghost;  // default: the file's
};

struct InspectRequest {
  InspectAction action = InspectAction::kDescribe;
  std::string path, output;
  std::size_t level = 0;               // kExtractLevel, kExtractBrick
  brickfmt::Vec3u brick{0, 0, 0};      // kExtractBrick
  std::optional<RebrickSpec> rebrick;  // kExtractBrick, kBricks
  // A series manifest's step (spec/SERIES.md): the action works on its file. Without it a
  // manifest is summarised (kDescribe) or its steps checked (kVerify).
  std::optional<std::int64_t> step;
  brickcli::CommonOptions common;
};

// Errors: kInvalidArgument naming the option and what it wants.
brickfmt::Result<InspectRequest> resolve_request(const InspectArgs& args);

}  // namespace brickinspect
