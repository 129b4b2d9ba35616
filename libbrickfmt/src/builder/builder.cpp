#include "brickfmt/builder.hpp"

#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "builder/brick_stager.hpp"
#include "builder/build_plan.hpp"
#include "builder/cascade.hpp"
#include "builder/file_assembler.hpp"
#include "core/api_errors.hpp"
#include "io/output_file.hpp"

namespace brickfmt {

namespace {
std::string mib(std::uint64_t b) { return std::to_string((b + (1 << 20) - 1) >> 20) + " MiB"; }

// The file's lossy-coding section from the per-brick results (in record order, so the
// same for every thread count).
LossyInfo summarize_losses(const detail::BuildPlan& plan, const std::vector<detail::BrickLoss>& losses) {
  LossyInfo l;
  const bool zfp = plan.encode.zfp_accuracy > 0;
  l.method = zfp ? LossyMethod::kZfpAccuracy : LossyMethod::kQuantize;
  l.bits = zfp ? 0 : static_cast<std::uint8_t>(plan.encode.quantize_bits);
  l.nominal_bound = zfp ? plan.encode.zfp_accuracy : 0.0;
  l.level_max_abs_error.assign(plan.desc.levels.size(), 0.0);
  for (std::size_t k = 0; k < plan.desc.levels.size(); ++k) {
    const std::uint64_t first = plan.level_first_record[k];
    const std::uint64_t end = k + 1 < plan.desc.levels.size() ? plan.level_first_record[k + 1] : plan.record_count;
    for (std::uint64_t i = first; i < end; ++i) {
      const detail::BrickLoss& b = losses[i];
      if (!b.lossy) continue;
      ++l.lossy_bricks;
      l.level_max_abs_error[k] = std::max(l.level_max_abs_error[k], b.max_abs_error);
      if (!zfp) l.nominal_bound = std::max(l.nominal_bound, b.nominal);
    }
    l.max_abs_error = std::max(l.max_abs_error, l.level_max_abs_error[k]);
  }
  return l;
}
}  // namespace

Result<BuildReport> build_file(SlabSource& source, const BuildOptions& options, const std::string& output_path) try {
  using namespace detail;
  const auto t0 = std::chrono::steady_clock::now();
  BRICKFMT_ASSIGN_OR_RETURN(BuildPlan plan, resolve_build_plan(source.describe(), options));
  if (plan.working_bytes > plan.memory_budget) {
    return out_of_memory("the memory budget of " + mib(plan.memory_budget) + " cannot hold the " +
                         mib(plan.working_bytes) + " of plane windows and buffers this volume needs with " +
                         std::to_string(plan.desc.brick_inner[2]) +
                         "-voxel bricks along z; raise the memory budget or use a smaller brick");
  }
  // Create the output first, so that an unwritable directory fails before any work.
  BRICKFMT_ASSIGN_OR_RETURN(OutputFile out, OutputFile::create(output_path));
  std::string dir = std::filesystem::path(output_path).parent_path().string();
  if (dir.empty()) dir = ".";
  BrickStager stager(plan.record_count, plan.memory_budget - plan.working_bytes, dir);

  // The build's own arena: its parallel loops use at most plan.threads threads, and no
  // process-wide limit is set, so the host program's TBB work (and other builds running
  // at the same time) keep their own concurrency. More threads than TBB's global limit
  // (the core count, unless the host raised it) are not created.
  tbb::task_arena arena(static_cast<int>(plan.threads));
  Result<CascadeResult> cascade = internal_error("not run");
  arena.execute([&] { cascade = run_cascade(source, plan, stager, options.progress); });
  if (!cascade) return cascade.status();

  IndexContents index;
  index.desc = plan.desc;
  index.records = std::move(cascade->records);
  index.level_first_record = plan.level_first_record;
  index.histograms = std::move(cascade->histograms);
  index.sub_brick_stats = std::move(cascade->sub_brick_stats);
  if (plan.encode.lossy()) index.desc.lossy = summarize_losses(plan, cascade->losses);
  // While the file is written the callback is asked again every 64 MiB: a large file
  // (gigabytes copied from the spill file) can still be cancelled before it is named.
  BuildProgress assembling;
  assembling.slices_done = assembling.slices_total = plan.desc.volume.dims[2];
  assembling.assembling = true;
  auto keep_going = [&](std::uint64_t written) {
    assembling.stored_bytes = written;
    return !options.progress || options.progress(assembling);
  };
  if (!keep_going(0)) return cancelled("cancelled while writing the file");
  BRICKFMT_ASSIGN_OR_RETURN(std::uint64_t file_bytes, assemble_file(out, index, stager, keep_going));
  BRICKFMT_RETURN_IF_ERROR(commit_file(out, index, options.fsync));

  BuildReport report;
  report.description = index.desc;
  report.input_bytes = product(plan.desc.volume.dims) * plan.desc.volume.voxel_bytes();
  report.file_bytes = file_bytes;
  report.bricks = index.records.size();
  for (const BrickRecord& r : index.records) {
    report.payload_bytes += r.stored_bytes;
    report.constant_bricks += r.is_constant();
  }
  report.working_bytes = plan.working_bytes;
  report.staged_in_memory = stager.memory_bytes();
  report.spilled_bytes = stager.spilled_bytes();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
} catch (...) {
  return detail::status_from_exception("build_file");
}

}  // namespace brickfmt
