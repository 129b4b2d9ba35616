// One brick-bench run, step by step: every setting built (each in a forked
// child, before any worker thread starts), each lossless file rendered and
// read along the camera paths, small bricks served by the rebricker from the
// largest, lossy files against the lossless base, and the level-of-detail and
// sampling-rate trades. The temporary files live in a work directory that is
// removed when the run ends (unless --keep).
#pragma once

#include <string>
#include <vector>

#include "bench_options.hpp"
#include "bench_results.hpp"

namespace brickbench {

struct BenchResults {
  RunInfo info;  // budgets still unset: they resolve against the rows
  std::vector<Row> rows;
};

// `command`: the command line, for the report. Errors: the input's, the builds',
// the renders' and reads', kIo (the work directory), kCancelled (interrupted).
brickfmt::Result<BenchResults> run_bench(const BenchRequest& request, const std::string& command);

}  // namespace brickbench
