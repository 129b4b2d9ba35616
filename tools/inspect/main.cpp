// brick-inspect: describe, list, verify and extract from a .brick file.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "atomic_output.hpp"
#include "brickfmt/rebrick.hpp"
#include "cli_common.hpp"
#include "cli_parse.hpp"
#include "inspect_actions.hpp"
#include "inspect_series.hpp"

using namespace brickcli;

int main(int argc, char** argv) {
  CLI::App app{"brick-inspect: describe, verify and extract from a .brick file."};
  app.footer(
      std::string("\nExamples:\n"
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
                  "Extracted voxels are raw little-endian, x fastest, components interleaved.\n") +
      kExitCodeHelp);
  std::string path, output, extract_brick, rebrick;
  int extract_level = -1;
  bool json = false, bricks = false, verify = false, quiet = false, check = false;
  unsigned threads = 0;
  std::optional<std::int64_t> step;
  app.add_option("file", path, ".brick file, or a series manifest (spec/SERIES.md)")->required();
  app.add_option("--step", step, "K: with a series manifest, work on step K's file");
  app.add_flag("--json", json, "machine-readable output (one JSON object)");
  app.add_flag("--bricks", bricks, "list every brick record (with --json: as JSON)");
  app.add_flag("--verify", verify, "check the index and every brick's checksum, decode every brick");
  app.add_flag("--check-levels", check,
               "recompute every coarse level from level 0 by the filter's definition and compare");
  app.add_option("--extract-level", extract_level, "write level L as raw voxels (no ghosts) to -o");
  app.add_option("--extract-brick", extract_brick, "L,X,Y,Z: write one brick with its ghost shell to -o");
  app.add_option("--rebrick", rebrick,
                 "INNER[,GHOST]: with --extract-brick or --bricks, go through the runtime rebricker\n"
                 "(small bricks served from the stored ones, as a renderer gets them)");
  app.add_option("-o,--output", output, "output file for --extract-*");
  app.add_option("--threads", threads, "threads for --verify (default: all cores)");
  app.add_flag("-q,--quiet", quiet, "no progress");
  app.set_version_flag("--version", version_string());
  if (auto stop = parse_command_line(app, argc, argv)) return *stop;
  auto fail = [](const brickfmt::Status& s) { return report_failure("brick-inspect", s); };
  if ((extract_level >= 0 || !extract_brick.empty()) && output.empty()) {
    return fail(brickfmt::invalid_argument("--extract-level and --extract-brick need -o OUT.raw"));
  }
  brickfmt::SeriesManifest series;
  auto target = brickinspect::resolve_step_file(path, step, &series);
  if (!target) return fail(target.status());
  if (!*target) return brickinspect::inspect_series(series, json, verify);
  path = **target;
  auto reader = brickfmt::Reader::open(path);
  if (!reader) return fail(reader.status());
  const brickfmt::Reader& r = *reader;

  // The runtime rebricker: a view with smaller bricks over a cache of stored ones.
  std::unique_ptr<brickfmt::BrickCache> cache;
  std::optional<brickfmt::RebrickedView> view;
  if (!rebrick.empty()) {
    const std::size_t comma = rebrick.find(',');
    const std::string a = rebrick.substr(0, comma), b = comma == std::string::npos ? "" : rebrick.substr(comma + 1);
    if (a.empty() || a.size() > 5 || a.find_first_not_of("0123456789") != std::string::npos || b.size() > 1 ||
        b.find_first_not_of("0123456789") != std::string::npos) {
      return fail(brickfmt::invalid_argument("--rebrick wants INNER[,GHOST], e.g. 16 or 16,1; got '" + rebrick + "'"));
    }
    const std::uint64_t n = std::stoull(a);
    const brickfmt::Vec3u inner{std::min(n, r.description().brick_inner[0]),
                                std::min(n, r.description().brick_inner[1]),
                                std::min(n, r.description().brick_inner[2])};
    cache = std::make_unique<brickfmt::BrickCache>(r, 256ull << 20, brickfmt::CachePolicy::kLru);
    auto v = brickfmt::RebrickedView::create(*cache, inner, b.empty() ? r.description().ghost : std::stoul(b));
    if (!v) return fail(v.status());
    view.emplace(std::move(*v));
    if (extract_brick.empty() && !bricks)
      return fail(brickfmt::invalid_argument("--rebrick goes with --extract-brick or --bricks"));
  }

  if (extract_level >= 0) {
    if (auto s = brickinspect::extract_level(r, static_cast<std::size_t>(extract_level), output); !s) return fail(s);
    if (!quiet && !json) std::fprintf(stderr, "wrote level %d to %s\n", extract_level, output.c_str());
    return kExitOk;
  }
  if (!extract_brick.empty()) {
    std::uint64_t v[4];
    int n = 0;
    std::string s = extract_brick + ",";
    for (std::size_t start = 0, comma; n < 4 && (comma = s.find(',', start)) != std::string::npos; start = comma + 1) {
      const std::string part = s.substr(start, comma - start);
      if (part.empty() || part.size() > 18 || part.find_first_not_of("0123456789") != std::string::npos) break;
      v[n++] = std::stoull(part);
    }
    if (n != 4 || std::count(s.begin(), s.end(), ',') != 4) {
      return fail(brickfmt::invalid_argument("--extract-brick wants L,X,Y,Z, got '" + extract_brick + "'"));
    }
    if (view) {
      const brickfmt::Vec3u p{v[1], v[2], v[3]};
      if (v[0] >= view->level_count())
        return fail(brickfmt::invalid_argument("level " + std::to_string(v[0]) + " does not exist"));
      std::vector<std::byte> buf(view->brick_bytes(v[0], p, true));
      if (auto st = view->read_brick(v[0], p, buf, true); !st) return fail(st);
      auto file = brickcli::AtomicOutput::create(output);
      if (!file) return fail(file.status());
      if (auto st = file->write(buf); !st) return fail(st);
      if (auto st = file->commit(); !st) return fail(st);
    } else if (auto st = brickinspect::extract_brick(r, v[0], {v[1], v[2], v[3]}, output); !st) {
      return fail(st);
    }
    if (!quiet && !json)
      std::fprintf(stderr, "wrote level %llu brick (%llu,%llu,%llu) with ghosts to %s\n", (unsigned long long)v[0],
                   (unsigned long long)v[1], (unsigned long long)v[2], (unsigned long long)v[3], output.c_str());
    return kExitOk;
  }
  if (verify) {
    const auto res = brickinspect::verify_file(r, threads, quiet || json);
    if (json) {
      nlohmann::json j{{"file", path},
                       {"ok", res.problems.empty()},
                       {"bricks", res.bricks},
                       {"checked_stored_bytes", res.checked_bytes},
                       {"problems", res.problems}};
      std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    } else {
      for (const auto& p : res.problems) std::fprintf(stderr, "brick-inspect: %s\n", p.c_str());
      std::printf("%s: %s: index ok, %llu bricks, %llu stored bytes checked, %zu problem(s)\n", path.c_str(),
                  res.problems.empty() ? "OK" : "DAMAGED", (unsigned long long)res.bricks,
                  (unsigned long long)res.checked_bytes, res.problems.size());
    }
    return res.problems.empty() ? kExitOk : kExitCorrupt;
  }
  if (check) {
    const auto res = brickinspect::check_levels(r);
    if (json) {
      nlohmann::json j{{"file", path},
                       {"ok", res.problems.empty()},
                       {"filter", brickfmt::filter_name(r.description().filter)},
                       {"voxels_checked", res.voxels_checked},
                       {"inexact_float_voxels", res.inexact_float_voxels},
                       {"within_lossy_bound_voxels", res.within_lossy_bound_voxels},
                       {"problems", res.problems}};
      std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    } else {
      for (const auto& p : res.problems) std::fprintf(stderr, "brick-inspect: %s\n", p.c_str());
      if (!res.not_applicable) {
        std::printf("%s: %s: %llu coarse voxels recomputed from level 0 by the %s definition; %llu differ%s\n",
                    path.c_str(), res.problems.empty() ? "OK" : "MISMATCH", (unsigned long long)res.voxels_checked,
                    brickfmt::filter_name(r.description().filter),
                    (unsigned long long)(res.problems.empty() ? 0 : res.problems.size()),
                    res.inexact_float_voxels ? (" (" + std::to_string(res.inexact_float_voxels) +
                                                " float voxels one ulp off the long-double reference)")
                                                   .c_str()
                                             : "");
        if (res.within_lossy_bound_voxels) {
          std::printf(
              "%s: lossy file: %llu coarse voxels differ from the definition within the recorded error bounds\n",
              path.c_str(), (unsigned long long)res.within_lossy_bound_voxels);
        }
      }
    }
    if (res.not_applicable) return kExitOk;
    return res.problems.empty() ? kExitOk : kExitFailure;
  }
  if (bricks && view) {
    const auto& d = r.description();
    nlohmann::json out = nlohmann::json::array();
    for (std::size_t k = 0; k < view->level_count(); ++k) {
      const brickfmt::Vec3u g = view->level(k).brick_grid;
      for (std::uint64_t i = 0; i < brickfmt::product(g); ++i) {
        const brickfmt::Vec3u p{i % g[0], (i / g[0]) % g[1], i / g[0] / g[1]};
        const brickfmt::RebrickedRecord rec = view->record(k, p);
        nlohmann::json mn = nlohmann::json::array(), mx = nlohmann::json::array();
        for (std::uint32_t c = 0; c < d.volume.components; ++c) {
          mn.push_back(brickinspect::scalar_json(d.volume.type, rec.min[c]));
          mx.push_back(brickinspect::scalar_json(d.volume.type, rec.max[c]));
        }
        out.push_back({{"level", k},
                       {"x", p[0]},
                       {"y", p[1]},
                       {"z", p[2]},
                       {"exact", rec.exact},
                       {"min", d.volume.components == 1 ? mn[0] : mn},
                       {"max", d.volume.components == 1 ? mx[0] : mx}});
      }
    }
    std::cout << out.dump(json ? 1 : -1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    return kExitOk;
  }
  if (bricks) {
    const auto b = brickinspect::bricks_json(r);
    if (json) {
      std::cout << b.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    } else {
      std::printf("%-5s %-6s %-6s %-6s %-14s %-12s %-6s %-8s %-s\n", "level", "x", "y", "z", "offset", "stored",
                  "codec", "const", "min..max");
      for (const auto& e : b) {
        std::printf("%-5d %-6llu %-6llu %-6llu %-14llu %-12llu %-6s %-8s %s..%s\n", e["level"].get<int>(),
                    (unsigned long long)e["x"].get<std::uint64_t>(), (unsigned long long)e["y"].get<std::uint64_t>(),
                    (unsigned long long)e["z"].get<std::uint64_t>(),
                    (unsigned long long)e["offset"].get<std::uint64_t>(),
                    (unsigned long long)e["stored_bytes"].get<std::uint64_t>(), e["codec"].get<std::string>().c_str(),
                    e["constant"].get<bool>() ? "yes" : "no", e["min"].dump().c_str(), e["max"].dump().c_str());
      }
    }
    return kExitOk;
  }
  if (json) {
    std::cout << brickinspect::describe_json(r).dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else {
    brickinspect::print_summary(r, path);
  }
  return kExitOk;
}
