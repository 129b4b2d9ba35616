// brick-convert's run step: open the input through the importers, withhold what may
// identify a patient, resolve the build for the volume, build, report.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "brickfmt/version.hpp"
#include "cli_common.hpp"
#include "convert_command.hpp"
#include "metadata_privacy.hpp"

namespace brickconv {
namespace {

using namespace brickcli;

int fail(const brickfmt::Status& s) { return report_failure("brick-convert", s); }

// The library speaks of the memory budget; on this command line it is --memory.
brickfmt::Status with_flag_hint(const brickfmt::Status& s) {
  if (s.code() != brickfmt::ErrorCode::kOutOfMemory) return s;
  return brickfmt::Status(s.code(), s.message() + " (--memory sets the budget)");
}

// What the file records about its making, beyond the source's own metadata.
brickfmt::Metadata converter_metadata(const ConvertCommand& c, std::size_t withheld) {
  brickfmt::Metadata m = {{"converter", std::string("brick-convert ") + brickfmt::library_version()},
                          {"converter_settings", c.settings}};
  // The file records only the count (spec §12); the explanation is for the person at the terminal.
  if (!c.keep_phi) m.emplace_back("withheld_metadata", std::to_string(withheld));
  return m;
}

void print_plan(const ConvertCommand& c, const VolumeInput& importer, const brickfmt::VolumeDesc& desc,
                const brickfmt::BuildOptions& resolved) {
  std::fprintf(stderr, "%s: %llux%llux%llu %s x%u (%s), %s; memory budget %s (working buffers %s)\n", c.input.c_str(),
               (unsigned long long)desc.dims[0], (unsigned long long)desc.dims[1], (unsigned long long)desc.dims[2],
               brickfmt::voxel_type_name(desc.type), desc.components, std::string(importer.format_name()).c_str(),
               format_bytes(brickfmt::product(desc.dims) * desc.voxel_bytes()).c_str(),
               format_bytes(resolved.memory_budget).c_str(),
               format_bytes(brickfmt::estimate_build_memory(desc, resolved)).c_str());
}

void print_report(const ConvertCommand& c, const brickfmt::BuildReport& r, const std::vector<std::string>& warnings,
                  std::size_t withheld) {
  const double ratio = r.file_bytes ? double(r.input_bytes) / double(r.file_bytes) : 0.0;
  const double mb_per_s = r.seconds > 0 ? double(r.input_bytes) / 1e6 / r.seconds : 0.0;
  if (c.json) {
    nlohmann::json j;
    j["output"] = c.output;
    j["input_bytes"] = r.input_bytes;
    j["file_bytes"] = r.file_bytes;
    j["payload_bytes"] = r.payload_bytes;
    j["compression_ratio"] = ratio;
    j["levels"] = r.description.levels.size();
    j["bricks"] = r.bricks;
    j["constant_bricks"] = r.constant_bricks;
    j["seconds"] = r.seconds;
    j["input_mb_per_s"] = mb_per_s;
    j["working_bytes"] = r.working_bytes;
    j["staged_in_memory_bytes"] = r.staged_in_memory;
    j["spilled_bytes"] = r.spilled_bytes;
    j["warnings"] = warnings;
    j["withheld_metadata"] = c.keep_phi ? nlohmann::json(nullptr) : nlohmann::json(withheld);
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else if (!c.quiet) {
    std::fprintf(stderr,
                 "wrote %s: %s (ratio %.2f), %zu levels, %llu bricks (%llu constant), %.2f s, %.0f MB/s; staged %s in "
                 "memory, %s spilled\n",
                 c.output.c_str(), format_bytes(r.file_bytes).c_str(), ratio, r.description.levels.size(),
                 (unsigned long long)r.bricks, (unsigned long long)r.constant_bricks, r.seconds, mb_per_s,
                 format_bytes(r.staged_in_memory).c_str(), format_bytes(r.spilled_bytes).c_str());
  }
}

}  // namespace

int run_convert(const ConvertCommand& c) {
  auto input = open_volume(c.input, c.format, c.import);
  if (!input) return fail(input.status());
  VolumeInput& importer = **input;
  const std::vector<std::string> warnings = importer.warnings();
  for (const auto& w : warnings) std::fprintf(stderr, "brick-convert: warning: %s\n", w.c_str());
  PrivacyFilteredSource filtered(importer);
  brickfmt::SlabSource& src = c.keep_phi ? static_cast<brickfmt::SlabSource&>(importer) : filtered;
  const brickfmt::VolumeDesc& desc = src.describe();

  brickfmt::BuildOptions options = c.build;
  options.extra_metadata = converter_metadata(c, filtered.withheld());
  if (!c.keep_phi && filtered.withheld() > 0 && !c.quiet && !c.json)
    std::fprintf(stderr,
                 "brick-convert: withheld %zu source field(s) that may identify a patient (convert with --keep-phi to "
                 "keep them)\n",
                 filtered.withheld());
  auto resolved = brickfmt::resolve_build_options(desc, options);
  if (!resolved) return fail(resolved.status());

  install_interrupt_handler();
  ProgressLine progress(!c.quiet && !c.json);
  resolved->progress = [&](const brickfmt::BuildProgress& p) {
    if (interrupted()) return false;
    const double f = p.slices_total ? static_cast<double>(p.slices_done) / static_cast<double>(p.slices_total) : 1.0;
    progress.update(f, p.input_bytes_done,
                    p.assembling ? "writing file"
                                 : "slice " + std::to_string(p.slices_done) + "/" + std::to_string(p.slices_total));
    return true;
  };
  if (!c.quiet && !c.json) print_plan(c, importer, desc, *resolved);
  auto report = brickfmt::build_file(src, *resolved, c.output);
  progress.finish();
  if (!report) {
    if (report.status().code() == brickfmt::ErrorCode::kCancelled && interrupted()) {
      std::fprintf(stderr, "brick-convert: interrupted; %s was not written\n", c.output.c_str());
      return kExitCancelled;
    }
    return fail(with_flag_hint(report.status()));
  }
  print_report(c, *report, warnings, filtered.withheld());
  return kExitOk;
}

}  // namespace brickconv
