#include "inspect_options.hpp"

#include <algorithm>

namespace brickinspect {
namespace {

using brickfmt::invalid_argument;

bool is_number(const std::string& s, std::size_t max_digits) {
  return !s.empty() && s.size() <= max_digits && s.find_first_not_of("0123456789") == std::string::npos;
}

brickfmt::Result<RebrickSpec> parse_rebrick(const std::string& text) {
  const std::size_t comma = text.find(',');
  const std::string a = text.substr(0, comma), b = comma == std::string::npos ? "" : text.substr(comma + 1);
  if (!is_number(a, 5) || !(b.empty() || is_number(b, 1)))
    return invalid_argument("--rebrick wants INNER[,GHOST], e.g. 16 or 16,1; got '" + text + "'");
  RebrickSpec s;
  s.inner = std::stoull(a);
  if (!b.empty()) s.ghost = static_cast<std::uint32_t>(std::stoul(b));
  return s;
}

// "L,X,Y,Z" → level and brick position.
brickfmt::Status parse_brick_address(const std::string& text, InspectRequest* r) {
  std::uint64_t v[4];
  int n = 0;
  const std::string s = text + ",";
  for (std::size_t start = 0, comma; n < 4 && (comma = s.find(',', start)) != std::string::npos; start = comma + 1) {
    const std::string part = s.substr(start, comma - start);
    if (!is_number(part, 18)) break;
    v[n++] = std::stoull(part);
  }
  if (n != 4 || std::count(s.begin(), s.end(), ',') != 4)
    return invalid_argument("--extract-brick wants L,X,Y,Z, got '" + text + "'");
  r->level = v[0];
  r->brick = {v[1], v[2], v[3]};
  return brickfmt::Status::ok();
}

InspectAction action_of(const InspectArgs& a) {
  if (a.extract_level >= 0) return InspectAction::kExtractLevel;
  if (!a.extract_brick.empty()) return InspectAction::kExtractBrick;
  if (a.verify) return InspectAction::kVerify;
  if (a.check_levels) return InspectAction::kCheckLevels;
  if (a.bricks) return InspectAction::kBricks;
  return InspectAction::kDescribe;
}

}  // namespace

void add_inspect_options(CLI::App& app, InspectArgs& a) {
  app.add_option("file", a.path, ".brick file, or a series manifest (spec/SERIES.md)")->required();
  app.add_option("--step", a.step, "K: with a series manifest, work on step K's file");
  app.add_flag("--bricks", a.bricks, "list every brick record (with --json: as JSON)");
  app.add_flag("--verify", a.verify, "check the index and every brick's checksum, decode every brick");
  app.add_flag("--check-levels", a.check_levels,
               "recompute every coarse level from level 0 by the filter's definition and compare");
  app.add_option("--extract-level", a.extract_level, "write level L as raw voxels (no ghosts) to -o");
  app.add_option("--extract-brick", a.extract_brick, "L,X,Y,Z: write one brick with its ghost shell to -o");
  app.add_option("--rebrick", a.rebrick,
                 "INNER[,GHOST]: with --extract-brick or --bricks, go through the runtime rebricker\n"
                 "(small bricks served from the stored ones, as a renderer gets them)");
  app.add_option("-o,--output", a.output, "output file for --extract-*");
  brickcli::add_common_options(app, a.common,
                               {.threads = "threads for --verify (default: all cores)",
                                .quiet = "no progress",
                                .json = "machine-readable output (one JSON object)"});
}

brickfmt::Result<InspectRequest> resolve_request(const InspectArgs& a) {
  InspectRequest r;
  r.action = action_of(a);
  r.path = a.path;
  r.output = a.output;
  r.common = a.common;
  r.step = a.step;
  if ((a.extract_level >= 0 || !a.extract_brick.empty()) && a.output.empty())
    return invalid_argument("--extract-level and --extract-brick need -o OUT.raw");
  if (!a.rebrick.empty()) {
    BRICKFMT_ASSIGN_OR_RETURN(r.rebrick, parse_rebrick(a.rebrick));
    if (a.extract_brick.empty() && !a.bricks)
      return invalid_argument("--rebrick goes with --extract-brick or --bricks");
  }
  if (r.action == InspectAction::kExtractLevel) r.level = static_cast<std::size_t>(a.extract_level);
  if (r.action == InspectAction::kExtractBrick) BRICKFMT_RETURN_IF_ERROR(parse_brick_address(a.extract_brick, &r));
  return r;
}

}  // namespace brickinspect
