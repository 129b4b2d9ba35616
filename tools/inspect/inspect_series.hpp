// brick-inspect on a series manifest (spec/SERIES.md): a summary of the steps, --verify
// of every step file against the manifest's sizes and checksums, or --step K to inspect
// one step's file with every other action.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "brickfmt/series.hpp"

namespace brickinspect {

// Prints the series (text, or one JSON object) and returns the exit code; with `verify`,
// checks each step's file first (exit 4 if one differs from the manifest, 3 if one is missing).
int inspect_series(const brickfmt::SeriesManifest& series, bool json, bool verify);

// The file brick-inspect works on: `path` itself, or for a manifest with --step K that
// step's file (a manifest without --step: nullopt, the summary is wanted).
// Errors: those of read_series_manifest; kInvalidArgument (no such step; --step on a file).
brickfmt::Result<std::optional<std::string>> resolve_step_file(const std::string& path,
                                                               std::optional<std::int64_t> step,
                                                               brickfmt::SeriesManifest* series);

}  // namespace brickinspect
