#include "inspect_series.hpp"

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli_common.hpp"

namespace brickinspect {

brickfmt::Result<std::optional<std::string>> resolve_step_file(const std::string& path,
                                                               std::optional<std::int64_t> step,
                                                               brickfmt::SeriesManifest* series) {
  if (!brickfmt::is_series_manifest(path)) {
    if (step)
      return brickfmt::invalid_argument("--step " + std::to_string(*step) + ": " + path +
                                        " is a single file, not a series manifest");
    return std::optional<std::string>(path);
  }
  BRICKFMT_ASSIGN_OR_RETURN(*series, brickfmt::read_series_manifest(path));
  if (!step) return std::optional<std::string>();
  const brickfmt::SeriesStep* s = brickfmt::find_series_step(*series, *step);
  if (!s) {
    return brickfmt::invalid_argument("--step " + std::to_string(*step) + ": " + path + " has no such step" +
                                      (series->steps.empty()
                                           ? std::string(" (it has none)")
                                           : " (steps " + std::to_string(series->steps.front().step) + " .. " +
                                                 std::to_string(series->steps.back().step) + ", " +
                                                 std::to_string(series->steps.size()) + " of them)"));
  }
  return std::optional<std::string>(brickfmt::series_step_path(*series, *s));
}

int inspect_series(const brickfmt::SeriesManifest& m, bool json, bool verify) {
  std::vector<std::string> problems;
  int rc = brickcli::kExitOk;
  std::uint64_t total = 0;
  for (const brickfmt::SeriesStep& s : m.steps) {
    total += s.file_bytes;
    if (!verify) continue;
    if (brickfmt::Status st = brickfmt::verify_series_step(m, s); !st) {
      problems.push_back(st.message());
      rc = std::max(rc, brickcli::exit_code_for(st));
    }
  }
  const auto& v = m.volume;
  if (json) {
    nlohmann::json steps = nlohmann::json::array();
    for (const brickfmt::SeriesStep& s : m.steps) {
      steps.push_back({{"step", s.step},
                       {"time", s.time},
                       {"file", s.file},
                       {"path", brickfmt::series_step_path(m, s)},
                       {"bytes", s.file_bytes}});
    }
    nlohmann::json j{{"series", m.path},
                     {"version", {m.version_major, m.version_minor}},
                     {"writer", m.writer},
                     {"pattern", m.pattern},
                     {"dims", v.dims},
                     {"type", brickfmt::voxel_type_name(v.type)},
                     {"components", v.components},
                     {"spacing", v.spacing},
                     {"origin", v.origin},
                     {"settings", m.settings},
                     {"step_count", m.steps.size()},
                     {"total_bytes", total},
                     {"steps", steps}};
    if (verify) {
      j["ok"] = problems.empty();
      j["problems"] = problems;
    }
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    return rc;
  }
  std::printf("%s: time series (manifest %u.%u, written by %s)\n", m.path.c_str(), m.version_major, m.version_minor,
              m.writer.empty() ? "?" : m.writer.c_str());
  std::printf("  volume    %llux%llux%llu %s x%u, spacing %g,%g,%g, origin %g,%g,%g\n", (unsigned long long)v.dims[0],
              (unsigned long long)v.dims[1], (unsigned long long)v.dims[2], brickfmt::voxel_type_name(v.type),
              v.components, v.spacing[0], v.spacing[1], v.spacing[2], v.origin[0], v.origin[1], v.origin[2]);
  std::printf("  settings  %s\n", m.settings.c_str());
  if (m.steps.empty()) {
    std::printf("  no steps yet\n");
  } else {
    std::printf("  %zu steps, %lld .. %lld, time %g .. %g, %s in all\n", m.steps.size(),
                (long long)m.steps.front().step, (long long)m.steps.back().step, m.steps.front().time,
                m.steps.back().time, brickcli::format_bytes(total).c_str());
    std::printf("  %-10s %-14s %-14s %s\n", "step", "time", "bytes", "file");
    for (const brickfmt::SeriesStep& s : m.steps) {
      std::printf("  %-10lld %-14.8g %-14llu %s\n", (long long)s.step, s.time, (unsigned long long)s.file_bytes,
                  s.file.c_str());
    }
  }
  if (verify) {
    for (const auto& p : problems) std::fprintf(stderr, "brick-inspect: %s\n", p.c_str());
    std::printf("%s: %s: %zu step file(s) checked against the manifest (size, XXH3-64), %zu problem(s)\n",
                m.path.c_str(), problems.empty() ? "OK" : "DAMAGED", m.steps.size(), problems.size());
  }
  return rc;
}

}  // namespace brickinspect
