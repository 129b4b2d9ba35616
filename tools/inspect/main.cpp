// brick-inspect: describe, list, verify, check and extract from a .brick file,
// directly or through the runtime rebricker.
#include <cstdio>
#include <memory>

#include "brickfmt/rebrick.hpp"
#include "cli_common.hpp"
#include "inspect_actions.hpp"
#include "inspect_options.hpp"
#include "inspect_series.hpp"
#include "tool_main.hpp"

using namespace brickcli;
using namespace brickinspect;

namespace {

constexpr const char* kTool = "brick-inspect";

int fail(const brickfmt::Status& s) { return report_failure(kTool, s); }

// The runtime rebricker: a view with smaller bricks over a cache of stored ones.
struct Rebricked {
  std::unique_ptr<brickfmt::BrickCache> cache;  // the view refers to it: it stays put
  std::optional<brickfmt::RebrickedView> view;
};

brickfmt::Status open_rebricked(const brickfmt::Reader& r, const RebrickSpec& spec, Rebricked* out) {
  const brickfmt::Vec3u& stored = r.description().brick_inner;
  const brickfmt::Vec3u inner{std::min(spec.inner, stored[0]), std::min(spec.inner, stored[1]),
                              std::min(spec.inner, stored[2])};
  out->cache = std::make_unique<brickfmt::BrickCache>(r, 256ull << 20, brickfmt::CachePolicy::kLru);
  BRICKFMT_ASSIGN_OR_RETURN(
      auto view, brickfmt::RebrickedView::create(*out->cache, inner, spec.ghost.value_or(r.description().ghost)));
  out->view.emplace(std::move(view));
  return brickfmt::Status::ok();
}

int run_extract_level(const InspectRequest& q, const brickfmt::Reader& r) {
  if (auto s = extract_level(r, q.level, q.output); !s) return fail(s);
  if (!q.common.quiet && !q.common.json) std::fprintf(stderr, "wrote level %zu to %s\n", q.level, q.output.c_str());
  return kExitOk;
}

int run_extract_brick(const InspectRequest& q, const brickfmt::Reader& r, const Rebricked& rb) {
  const brickfmt::Status s =
      rb.view ? extract_brick(*rb.view, q.level, q.brick, q.output) : extract_brick(r, q.level, q.brick, q.output);
  if (!s) return fail(s);
  if (!q.common.quiet && !q.common.json)
    std::fprintf(stderr, "wrote level %zu brick (%llu,%llu,%llu) with ghosts to %s\n", q.level,
                 (unsigned long long)q.brick[0], (unsigned long long)q.brick[1], (unsigned long long)q.brick[2],
                 q.output.c_str());
  return kExitOk;
}

void print_problems(const std::vector<std::string>& problems) {
  for (const auto& p : problems) std::fprintf(stderr, "%s: %s\n", kTool, p.c_str());
}

int run_verify(const InspectRequest& q, const brickfmt::Reader& r) {
  const VerifyResult res = verify_file(r, q.common.threads, q.common.quiet || q.common.json);
  if (q.common.json) {
    print_json({{"file", q.path},
                {"ok", res.problems.empty()},
                {"bricks", res.bricks},
                {"checked_stored_bytes", res.checked_bytes},
                {"problems", res.problems}});
  } else {
    print_problems(res.problems);
    std::printf("%s: %s: index ok, %llu bricks, %llu stored bytes checked, %zu problem(s)\n", q.path.c_str(),
                res.problems.empty() ? "OK"
                : res.unreadable     ? "UNREADABLE"
                                     : "DAMAGED",
                (unsigned long long)res.bricks, (unsigned long long)res.checked_bytes, res.problems.size());
  }
  return res.problems.empty() ? kExitOk : res.unreadable ? kExitIo : kExitCorrupt;
}

void print_check_levels(const InspectRequest& q, const char* filter, const CheckLevelsResult& res) {
  if (res.not_applicable) return;
  std::printf("%s: %s: %llu coarse voxels recomputed from level 0 by the %s definition; %llu differ\n", q.path.c_str(),
              res.problems.empty() ? "OK" : "MISMATCH", (unsigned long long)res.voxels_checked, filter,
              (unsigned long long)res.problems.size());
  if (res.within_lossy_bound_voxels)
    std::printf("%s: lossy file: %llu coarse voxels differ from the definition within the recorded error bounds\n",
                q.path.c_str(), (unsigned long long)res.within_lossy_bound_voxels);
}

int run_check_levels(const InspectRequest& q, const brickfmt::Reader& r) {
  const CheckLevelsResult res = check_levels(r);
  const char* filter = brickfmt::downsample_filter_name(r.description().downsample);
  if (q.common.json) {
    print_json({{"file", q.path},
                {"ok", res.problems.empty()},
                {"filter", filter},
                {"voxels_checked", res.voxels_checked},
                {"within_lossy_bound_voxels", res.within_lossy_bound_voxels},
                {"problems", res.problems}});
  } else {
    print_problems(res.problems);
    print_check_levels(q, filter, res);
  }
  if (res.not_applicable) return kExitOk;
  return res.problems.empty() ? kExitOk : kExitFailure;
}

int run_bricks(const InspectRequest& q, const brickfmt::Reader& r, const Rebricked& rb) {
  if (rb.view)
    print_json(rebricked_bricks_json(r, *rb.view), q.common.json ? 1 : -1);
  else if (q.common.json)
    print_json(bricks_json(r), 1);
  else
    print_bricks_table(bricks_json(r));
  return kExitOk;
}

int run_file(const InspectRequest& q) {
  auto reader = brickfmt::Reader::open(q.path);
  if (!reader) return fail(reader.status());
  const brickfmt::Reader& r = *reader;
  Rebricked rb;
  if (q.rebrick)
    if (auto s = open_rebricked(r, *q.rebrick, &rb); !s) return fail(s);
  switch (q.action) {
    case InspectAction::kExtractLevel:
      return run_extract_level(q, r);
    case InspectAction::kExtractBrick:
      return run_extract_brick(q, r, rb);
    case InspectAction::kVerify:
      return run_verify(q, r);
    case InspectAction::kCheckLevels:
      return run_check_levels(q, r);
    case InspectAction::kBricks:
      return run_bricks(q, r, rb);
    case InspectAction::kDescribe:
      break;
  }
  if (q.common.json)
    print_json(describe_json(r));
  else
    print_summary(r, q.path);
  return kExitOk;
}

// A series manifest (spec/SERIES.md): its summary or --verify of its steps, or with
// --step K any action on step K's file.
int run(const InspectRequest& q) {
  brickfmt::SeriesManifest series;
  auto target = resolve_step_file(q.path, q.step, &series);
  if (!target) return fail(target.status());
  if (*target) {
    InspectRequest on_file = q;
    on_file.path = **target;
    return run_file(on_file);
  }
  if (q.action != InspectAction::kDescribe && q.action != InspectAction::kVerify)
    return fail(brickfmt::invalid_argument(q.path +
                                           " is a series manifest: --extract-level, --extract-brick, --check-levels "
                                           "and --bricks work on one step's file (--step K)"));
  return inspect_series(series, q.common.json, q.action == InspectAction::kVerify);
}

int run_command_line(const InspectArgs& args) {
  const auto request = resolve_request(args);
  if (!request) return fail(request.status());
  return run(*request);
}

}  // namespace

int main(int argc, char** argv) {
  return tool_main<InspectArgs>(
      argc, argv, "brick-inspect: describe, verify and extract from a .brick file.",
      "\nExamples:\n"
      "  brick-inspect ct.brick                      human summary\n"
      "  brick-inspect ct.brick --json               the same as JSON\n"
      "  brick-inspect ct.brick --bricks --json      every brick record\n"
      "  brick-inspect ct.brick --verify             check every checksum and decode every brick\n"
      "  brick-inspect ct.brick --check-levels       coarse levels equal the exact mean of level 0\n"
      "  brick-inspect ct.brick --extract-level 2 -o level2.raw\n"
      "  brick-inspect ct.brick --extract-brick 0,1,2,3 -o brick.raw   (with its ghost shell)\n"
      "  brick-inspect ct.brick --rebrick 16,1 --extract-brick 0,5,2,7 -o small.raw\n"
      "  brick-inspect ct.brick --rebrick 16 --bricks --json   (small-brick records, no decoding)\n"
      "  brick-inspect out.series.json               a time series: its steps (--verify: their checksums)\n"
      "  brick-inspect out.series.json --step 12 --verify   step 12's file, with any action\n\n"
      "Extracted voxels are raw little-endian, x fastest, components interleaved.\n",
      add_inspect_options, run_command_line);
}
