// A time series of .brick files: one file per step and a small JSON manifest that lists
// them (spec/SERIES.md). The streaming writer (brickfmt/stream.h) and the capture
// interposer write it after every step; brick-inspect, brick-view and the Python package
// read it.
//
//   auto series = brickfmt::read_series_manifest("out.series.json");
//   const brickfmt::SeriesStep* s = brickfmt::find_series_step(*series, 12);   // step index 12
//   auto reader = brickfmt::Reader::open(brickfmt::series_step_path(*series, *s));
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "brickfmt/export.hpp"
#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"

namespace brickfmt {

// The manifest version this library writes; readers reject another major version.
inline constexpr std::uint32_t kSeriesVersionMajor = 1;
inline constexpr std::uint32_t kSeriesVersionMinor = 0;

struct SeriesStep {
  std::int64_t step = 0;  // the step's index (strictly increasing through the manifest)
  double time = 0;        // the simulation time the step holds (finite)
  std::string file;       // as in the manifest: relative to its directory (or absolute)
  std::uint64_t file_bytes = 0;
  std::uint64_t file_xxh3 = 0;  // XXH3-64 (seed 0) of the whole file
};

struct SeriesManifest {
  std::uint32_t version_major = kSeriesVersionMajor;
  std::uint32_t version_minor = kSeriesVersionMinor;
  std::string writer;   // "brickfmt-stream 0.1.0", "brick-capture 0.1.0"
  std::string pattern;  // how the writer named the files (informative; readers use `file`)
  // dims, type, components, spacing and origin of every step (no metadata).
  VolumeDesc volume;
  std::string settings;  // the build settings, as the files' converter_settings
  std::vector<SeriesStep> steps;
  std::string path;  // where it was read from (set by read_series_manifest; not written)
};

// Parses and checks a manifest: its format name and version, every field's type and
// range, steps strictly increasing. Reads at most 256 MiB.
// Errors: kIo (cannot read), kCorrupt (not a series manifest, a field wrong: the message
// names it), kUnsupported (another major version).
BRICKFMT_API Result<SeriesManifest> read_series_manifest(const std::string& path);
BRICKFMT_API Result<SeriesManifest> parse_series_manifest(const std::string& json_text, const std::string& path);
// The JSON text of a manifest (what the writers store), ending in a newline.
BRICKFMT_API std::string encode_series_manifest(const SeriesManifest& manifest);

// True when the file starts like a series manifest (a JSON object naming the format), so
// tools can take a manifest wherever they take a .brick file.
BRICKFMT_API bool is_series_manifest(const std::string& path);

// The step with this index, or null.
BRICKFMT_API const SeriesStep* find_series_step(const SeriesManifest& manifest, std::int64_t step);
// The step's file: `file` resolved against the manifest's directory.
BRICKFMT_API std::string series_step_path(const SeriesManifest& manifest, const SeriesStep& step);
// Checks the step's file against the manifest: size and XXH3-64 of its bytes.
// Errors: kIo (missing, unreadable), kCorrupt (size or checksum differ: names both values).
BRICKFMT_API Status verify_series_step(const SeriesManifest& manifest, const SeriesStep& step);
// XXH3-64 (seed 0) of a whole file, read in large pieces. Errors: kIo.
BRICKFMT_API Result<std::uint64_t> checksum_whole_file(const std::string& path, std::uint64_t* bytes);

}  // namespace brickfmt
