// brick-rebrick: rewrite a .brick file with another brick size, ghost, codec,
// layout or sub-brick statistics, streaming level 0 through a brick cache with
// bounded memory and never touching the original input. Coarse levels are
// rebuilt from level 0 by the same exact filters, so the result equals a native
// conversion of the original input with the new settings, voxel for voxel and
// record for record (a lossy input: of its decoded values).
#include <CLI/CLI.hpp>
#include <cstdio>

#include "brickfmt/builder.hpp"
#include "brickfmt/rebrick.hpp"
#include "cli_common.hpp"
#include "cli_options.hpp"
#include "rebrick_options.hpp"
#include "tool_main.hpp"

using namespace brickcli;
using namespace brickrebrick;

namespace {

constexpr const char* kTool = "brick-rebrick";

// The cache holds the stored level-0 bricks the builder's slab reads: a slab can
// straddle two stored rows when the new z size does not divide the old. The
// builder gets the rest of the budget. Errors: kOutOfMemory.
brickfmt::Result<std::uint64_t> cache_bytes_for(const brickfmt::Reader& reader, std::uint64_t budget) {
  const auto& l0 = reader.level(0);
  std::uint64_t row = 0;
  for (std::uint64_t y = 0; y < l0.brick_grid[1]; ++y)
    for (std::uint64_t x = 0; x < l0.brick_grid[0]; ++x) row += reader.brick_bytes(0, {x, y, 0}, true);
  const std::uint64_t cache_bytes = 2 * row;
  if (cache_bytes >= budget)
    return brickfmt::out_of_memory("the memory budget of " + format_bytes(budget) +
                                   " cannot hold two rows of stored bricks (" + format_bytes(cache_bytes) +
                                   "); raise --memory");
  return cache_bytes;
}

void print_report(const RebrickRequest& r, const brickfmt::BuildReport& report, const brickfmt::CacheCounters& c,
                  std::uint64_t cache_bytes) {
  if (r.common.json) {
    print_json({{"output", r.output},
                {"file_bytes", report.file_bytes},
                {"seconds", report.seconds},
                {"bricks", report.bricks},
                {"stored_bricks_decoded", c.misses},
                {"stored_bytes_read", c.bytes_read},
                {"cache_bytes", cache_bytes},
                {"spilled_bytes", report.spilled_bytes}});
  } else if (!r.common.quiet) {
    std::fprintf(
        stderr, "wrote %s: %s, %llu bricks, %.2f s; decoded %llu stored bricks once each (%s read), cache %s\n",
        r.output.c_str(), format_bytes(report.file_bytes).c_str(), (unsigned long long)report.bricks, report.seconds,
        (unsigned long long)c.misses, format_bytes(c.bytes_read).c_str(), format_bytes(cache_bytes).c_str());
  }
}

int run(const RebrickRequest& r) {
  auto reader = brickfmt::Reader::open(r.input);
  if (!reader) return report_failure(kTool, reader.status());
  brickfmt::BuildOptions opt = build_options_for(r, *reader);
  const std::uint64_t budget = r.memory_budget.value_or(brickfmt::default_memory_budget());
  const auto cache_bytes = cache_bytes_for(*reader, budget);
  if (!cache_bytes) return report_failure(kTool, cache_bytes.status());
  opt.memory_budget = budget - *cache_bytes;
  brickfmt::BrickCache cache(*reader, *cache_bytes, brickfmt::CachePolicy::kLru);
  brickfmt::BrickFileSource source(cache, 0);

  install_interrupt_handler();
  ProgressLine progress(!r.common.quiet && !r.common.json);
  opt.progress = [&](const brickfmt::BuildProgress& p) {
    if (interrupted()) return false;
    progress.update(p.slices_total ? double(p.slices_done) / double(p.slices_total) : 1.0, p.input_bytes_done,
                    p.assembling ? "writing file"
                                 : "slice " + std::to_string(p.slices_done) + "/" + std::to_string(p.slices_total));
    return true;
  };
  auto report = brickfmt::build_file(source, opt, r.output);
  progress.finish();
  if (!report) {
    if (report.status().code() == brickfmt::ErrorCode::kCancelled && interrupted()) {
      std::fprintf(stderr, "%s: interrupted; %s was not written\n", kTool, r.output.c_str());
      return kExitCancelled;
    }
    return report_failure(kTool, report.status());
  }
  print_report(r, *report, cache.counters(), *cache_bytes);
  return kExitOk;
}

int run_command_line(const RebrickArgs& args) {
  const auto request = resolve_request(args);
  if (!request) return report_failure(kTool, request.status());
  return run(*request);
}

}  // namespace

int main(int argc, char** argv) {
  return tool_main<RebrickArgs>(
      argc, argv,
      "brick-rebrick: rewrite a .brick file with other bricks, ghosts, codec or layout, without the original input.",
      "\nSettings not given are kept from the input file.\n\nExamples:\n"
      "  brick-rebrick ct.brick -o ct32.brick --brick 32 --ghost 2\n"
      "  brick-rebrick ct.brick -o ct-zstd.brick --codec zstd:9 --layout morton --memory 512MiB\n\n",
      add_rebrick_options, run_command_line);
}
