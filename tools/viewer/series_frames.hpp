// brick-view over a series manifest (spec/SERIES.md): which steps to render, one value
// range for all of them, and the per-step output names.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "brickfmt/series.hpp"
#include "view_options.hpp"

namespace brickview {

// --step K: that step; otherwise every step ("--frames across steps": one view each, so
// --frames must stay 1). Errors: kInvalidArgument (no such step; no steps; --frames > 1).
brickfmt::Status select_steps(const brickfmt::SeriesManifest& series, std::optional<std::int64_t> step, unsigned frames,
                              std::vector<const brickfmt::SeriesStep*>* out);

// The finite stored range of `component` over the steps' level 0 (from their stored
// per-level statistics, no decoding), as --range. Errors: those of Reader::open.
brickfmt::Result<std::pair<double, double>> series_value_range(const brickfmt::SeriesManifest& series,
                                                               const std::vector<const brickfmt::SeriesStep*>& steps,
                                                               std::uint32_t component);

// "frame.png" → "frame-0012.png" for step 12 ("" stays "").
std::string numbered_step(const std::string& path, std::int64_t step);

// The request for one step: its file, and with `numbered` (several steps) the image,
// --stats and --classify outputs named by the step's index.
ViewRequest step_request(const ViewRequest& q, const brickfmt::SeriesManifest& series, const brickfmt::SeriesStep& step,
                         bool numbered);

}  // namespace brickview
