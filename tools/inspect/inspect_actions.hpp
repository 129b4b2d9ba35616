// brick-inspect's actions, one file each: describe and list bricks (text and
// JSON), verify, check levels, extract. Each computes a value or returns a
// Status; main prints the value and maps the Status to an exit code.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "brickfmt/reader.hpp"
#include "brickfmt/rebrick.hpp"

namespace brickinspect {

nlohmann::json describe_json(const brickfmt::Reader& r);
void print_summary(const brickfmt::Reader& r, const std::string& path);
nlohmann::json bricks_json(const brickfmt::Reader& r);
// The rebricked view's small-brick records (min, max, exact), computed without decoding.
nlohmann::json rebricked_bricks_json(const brickfmt::Reader& r, const brickfmt::RebrickedView& view);
// bricks_json as a table, one line per brick.
void print_bricks_table(const nlohmann::json& bricks);
nlohmann::json scalar_json(brickfmt::VoxelType t, const brickfmt::ScalarBits& s);

struct VerifyResult {
  std::uint64_t bricks = 0, checked_bytes = 0;
  std::vector<std::string> problems;  // one line each: level, brick, what
  bool unreadable = false;            // some brick could not be read (kIo): the file is not known to be damaged
};
VerifyResult verify_file(const brickfmt::Reader& r, unsigned threads, bool quiet);

struct CheckLevelsResult {
  std::uint64_t voxels_checked = 0;
  std::uint64_t inexact_float_voxels = 0;       // float means one ulp from the long-double reference
  std::uint64_t within_lossy_bound_voxels = 0;  // lossy files: differ, but within the recorded bounds
  bool not_applicable = false;
  std::vector<std::string> problems;
};
// Recomputes every coarse level from level 0 (mean, min, max, nearest) and compares
// (lossy files: within level k's recorded bound plus level 0's).
CheckLevelsResult check_levels(const brickfmt::Reader& r);

// Level `level` as raw voxels (no ghosts), written atomically. Errors: kInvalidArgument
// (no such level), the reader's, kIo.
brickfmt::Status extract_level(const brickfmt::Reader& r, std::size_t level, const std::string& out);
// One brick with its ghost shell, from the file or from a rebricked view of it, written
// atomically. Errors: kInvalidArgument (no such level or brick), the source's, kIo.
brickfmt::Status extract_brick(const brickfmt::Reader& r, std::size_t level, const brickfmt::Vec3u& pos,
                               const std::string& out);
brickfmt::Status extract_brick(const brickfmt::RebrickedView& view, std::size_t level, const brickfmt::Vec3u& pos,
                               const std::string& out);

}  // namespace brickinspect
