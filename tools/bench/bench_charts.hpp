// brick-bench's PNG charts, one per trade: stored size, render, build and read
// time against brick size (the rebricker's served sizes beside the stored ones),
// ghost overhead measured against the formula, lossy size against PSNR, and
// render time against image error for the level-of-detail bias and the rate.
#pragma once

#include <string>
#include <vector>

#include "bench_results.hpp"
#include "brickfmt/status.hpp"

namespace brickbench {

// One chart per trade with points into `dir` (created); returns the paths written.
// Errors: kIo, and those of write_line_chart (kUnsupported without a font).
brickfmt::Result<std::vector<std::string>> write_plots(const std::string& dir, const RunInfo& info,
                                                       const std::vector<Row>& rows);

}  // namespace brickbench
