// brick-view over a series manifest (spec/SERIES.md): which steps to render, one value
// range for all of them, and the per-step output names.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "brickfmt/series.hpp"

namespace brickview {

// --step K: that step; otherwise every step ("--frames across steps": one view each, so
// --frames must stay 1). Errors: kInvalidArgument (no such step; no steps; --frames > 1).
brickfmt::Status select_steps(const brickfmt::SeriesManifest& series, std::optional<std::int64_t> step, unsigned frames,
                              std::vector<const brickfmt::SeriesStep*>* out);

// "LO,HI": the finite stored range of `component` over the steps' level 0 (from their
// stored per-level statistics, no decoding), for --range. Errors: those of Reader::open.
brickfmt::Result<std::string> series_value_range(const brickfmt::SeriesManifest& series,
                                                 const std::vector<const brickfmt::SeriesStep*>& steps,
                                                 std::uint32_t component);

// "frame.png" → "frame-0012.png" for step 12 ("" stays "").
std::string numbered_step(const std::string& path, std::int64_t step);

}  // namespace brickview
