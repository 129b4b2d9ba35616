// brick-rebrick: rewrite a .brick file with another brick size, ghost, codec,
// layout or sub-brick statistics, streaming level 0 through a brick cache with
// bounded memory and never touching the original input. Coarse levels are
// rebuilt from level 0 by the same exact filters, so the result equals a native
// conversion of the original input with the new settings, voxel for voxel and
// record for record.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "brickfmt/builder.hpp"
#include "brickfmt/rebrick.hpp"
#include "brickfmt/version.hpp"
#include "cli_common.hpp"
#include "cli_parse.hpp"

using namespace brickcli;

int main(int argc, char** argv) {
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  CLI::App app{
      "brick-rebrick: rewrite a .brick file with other bricks, ghosts, codec or layout, without the original input."};
  app.footer(
      std::string("\nSettings not given are kept from the input file.\n\nExamples:\n"
                  "  brick-rebrick ct.brick -o ct32.brick --brick 32 --ghost 2\n"
                  "  brick-rebrick ct.brick -o ct-zstd.brick --codec zstd:9 --layout morton --memory 512MiB\n\n") +
      kExitCodeHelp);
  std::string in, out, brick, codec, layout, filter, shuffle = "auto", memory, sub_stats = "keep";
  int ghost = -1;
  std::uint64_t seed = 0;
  unsigned threads = 0;
  bool quiet = false, json = false, fsync = false;
  app.add_option("input", in, "input .brick file")->required();
  app.add_option("-o,--output", out, "output .brick file (written atomically)")->required();
  app.add_option("--brick", brick, "inner brick size: N or X,Y,Z (default: the input's)");
  app.add_option("--ghost", ghost, "ghost voxels, 0..4 (default: the input's)");
  app.add_option(
      "--codec", codec,
      "none | lz4 | lz4hc[:L] | zstd[:L] | bzip2[:L] | zfp:accuracy=TOL (default: the input's; lz4 for a zfp input)");
  app.add_option("--shuffle", shuffle, "auto|on|off (default auto)");
  app.add_option("--layout", layout, "scanline|morton|hilbert|random (default: the input's)");
  app.add_option("--seed", seed, "seed for --layout random");
  app.add_option("--filter", filter, "mean|median|min|max|mode|nearest (default: the input's)");
  app.add_option("--sub-brick-stats", sub_stats,
                 "keep (the input's shapes that still fit), none, or sizes like 16,32 or 16:2");
  app.add_option("--memory", memory, "memory budget for the whole run (default: min(2 GiB, RAM/4))");
  app.add_option("--threads", threads, "worker threads (default: all cores)");
  app.add_flag("--fsync", fsync, "fsync the file before renaming it into place");
  app.add_flag("-q,--quiet", quiet, "no progress or summary");
  app.add_flag("--json", json, "print the result as one JSON object");
  app.set_version_flag("--version", version_string());
  if (auto stop = parse_command_line(app, argc, argv)) return *stop;
  auto fail = [](const brickfmt::Status& s) { return report_failure("brick-rebrick", s); };
  auto usage = [&](const std::string& m) { return fail(brickfmt::invalid_argument(m)); };

  auto reader = brickfmt::Reader::open(in);
  if (!reader) return fail(reader.status());
  const brickfmt::FileDescription& d = reader->description();
  brickfmt::BuildOptions opt;
  opt.brick_inner = d.brick_inner;
  opt.ghost = d.ghost;
  opt.chain.codec = d.codec;
  // A lossy input is rewritten exactly (lz4) unless --codec says otherwise: coding its decoded
  // values lossily again would add a second error that the new file could not record
  // against the original.
  if (d.lossy && brickfmt::codec_is_lossy(d.codec.id))
    opt.chain.codec = brickfmt::CodecSpec{brickfmt::CodecId::kLz4, 0};
  opt.layout = d.layout;
  opt.layout_seed = d.layout_seed;
  opt.downsample = d.downsample;
  if (!brick.empty()) {
    auto b = parse_vec3u(brick, true);
    if (!b) return usage("--brick must be N or X,Y,Z, got '" + brick + "'");
    opt.brick_inner = *b;
  }
  if (ghost >= 0) opt.ghost = static_cast<std::uint32_t>(ghost);
  if (!codec.empty()) {
    auto c = brickfmt::parse_codec_spec(codec);
    if (!c) return fail(c.status());
    opt.chain.codec = *c;
  }
  auto shuffle_mode = brickfmt::parse_shuffle_mode(shuffle);
  if (!shuffle_mode) return usage("--shuffle must be auto, on or off");
  opt.chain = brickfmt::make_codec_chain(opt.chain.codec, *shuffle_mode);
  if (!layout.empty()) {
    auto l = brickfmt::parse_layout(layout);
    if (!l) return usage("--layout must be scanline, morton, hilbert or random");
    opt.layout = *l;
    opt.layout_seed = seed;
  }
  if (!filter.empty()) {
    auto f = brickfmt::parse_downsample_filter(filter);
    if (!f) return usage("--filter must be mean, median, min, max, mode or nearest");
    opt.downsample = *f;
  }
  opt.sub_brick_stats.emplace();  // what the options below say, not the library's rule
  if (sub_stats == "keep") {
    for (const auto& t : reader->sub_brick_stats()) {
      if (t.inner[0] <= opt.brick_inner[0] && t.inner[1] <= opt.brick_inner[1] && t.inner[2] <= opt.brick_inner[2]) {
        opt.sub_brick_stats->push_back({t.inner, t.ghost});
      }
    }
  } else if (sub_stats != "none") {
    std::string list = sub_stats + ",";
    for (std::size_t start = 0, comma; (comma = list.find(',', start)) != std::string::npos; start = comma + 1) {
      const std::string item = list.substr(start, comma - start);
      const std::size_t colon = item.find(':');
      const std::string size = item.substr(0, colon), g = colon == std::string::npos ? "" : item.substr(colon + 1);
      if (size.empty() || size.find_first_not_of("0123456789") != std::string::npos || size.size() > 6 ||
          g.find_first_not_of("0123456789") != std::string::npos || g.size() > 1) {
        return usage("--sub-brick-stats wants keep, none or sizes like 16,32 or 16:2");
      }
      const std::uint64_t n = std::stoull(size);
      opt.sub_brick_stats->push_back({{n, n, n}, g.empty() ? opt.ghost : static_cast<std::uint32_t>(std::stoul(g))});
    }
  }
  opt.threads = threads;
  opt.fsync = fsync;

  // The cache holds one row of stored level-0 bricks (the slab the builder reads);
  // the builder gets the rest of the budget.
  std::uint64_t budget = brickfmt::default_memory_budget();
  if (!memory.empty()) {
    auto m = parse_size(memory);
    if (!m || *m == 0) return usage("--memory must be a size like 512MiB, got '" + memory + "'");
    budget = *m;
  }
  const auto& l0 = reader->level(0);
  std::uint64_t row = 0;
  for (std::uint64_t y = 0; y < l0.brick_grid[1]; ++y)
    for (std::uint64_t x = 0; x < l0.brick_grid[0]; ++x) row += reader->brick_bytes(0, {x, y, 0}, true);
  // A slab can straddle two stored rows when the new z size does not divide the old.
  const std::uint64_t cache_bytes = 2 * row;
  if (cache_bytes >= budget) {
    return fail(brickfmt::out_of_memory("the memory budget of " + format_bytes(budget) +
                                        " cannot hold two rows of stored bricks (" + format_bytes(cache_bytes) +
                                        "); raise --memory"));
  }
  opt.memory_budget = budget - cache_bytes;
  brickfmt::BrickCache cache(*reader, cache_bytes, brickfmt::CachePolicy::kLru);
  brickfmt::BrickFileSource source(cache, 0);
  opt.extra_metadata = {
      {"converter", std::string("brick-rebrick ") + brickfmt::library_version()},
      {"converter_settings", "brick=" + std::to_string(opt.brick_inner[0]) + "," + std::to_string(opt.brick_inner[1]) +
                                 "," + std::to_string(opt.brick_inner[2]) + " ghost=" + std::to_string(opt.ghost) +
                                 " codec=" + brickfmt::to_string(opt.chain.codec) + " shuffle=" + shuffle +
                                 " layout=" + brickfmt::layout_name(opt.layout) +
                                 " filter=" + brickfmt::downsample_filter_name(opt.downsample)}};

  install_interrupt_handler();
  ProgressLine progress(!quiet && !json);
  opt.progress = [&](const brickfmt::BuildProgress& p) {
    if (interrupted()) return false;
    progress.update(p.slices_total ? double(p.slices_done) / double(p.slices_total) : 1.0, p.input_bytes_done,
                    p.assembling ? "writing file"
                                 : "slice " + std::to_string(p.slices_done) + "/" + std::to_string(p.slices_total));
    return true;
  };
  auto report = brickfmt::build_file(source, opt, out);
  progress.finish();
  if (!report) {
    if (report.status().code() == brickfmt::ErrorCode::kCancelled && interrupted()) {
      std::fprintf(stderr, "brick-rebrick: interrupted; %s was not written\n", out.c_str());
      return kExitCancelled;
    }
    return fail(report.status());
  }
  const auto c = cache.counters();
  if (json) {
    nlohmann::json j{{"output", out},
                     {"file_bytes", report->file_bytes},
                     {"seconds", report->seconds},
                     {"bricks", report->bricks},
                     {"stored_bricks_decoded", c.misses},
                     {"stored_bytes_read", c.bytes_read},
                     {"cache_bytes", cache_bytes},
                     {"spilled_bytes", report->spilled_bytes}};
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else if (!quiet) {
    std::fprintf(
        stderr, "wrote %s: %s, %llu bricks, %.2f s; decoded %llu stored bricks once each (%s read), cache %s\n",
        out.c_str(), format_bytes(report->file_bytes).c_str(), (unsigned long long)report->bricks, report->seconds,
        (unsigned long long)c.misses, format_bytes(c.bytes_read).c_str(), format_bytes(cache_bytes).c_str());
  }
  return kExitOk;
}
