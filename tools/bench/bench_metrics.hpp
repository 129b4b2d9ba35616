// brick-bench's arithmetic, apart from any I/O so the tests can check it:
// ghost overhead (formula and measured over a file's bricks), data error
// (max |a − b|, PSNR over the data range), and the recommendation.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "brickfmt/geometry.hpp"
#include "brickfmt/types.hpp"

namespace brickbench {

// Stored voxels per inner voxel of an interior brick: Π (b_i + 2g) / b_i
// (for a cubic brick ((b + 2g) / b)^3, the dissertation's Fig. 3.6 formula).
double ghost_overhead_formula(const brickfmt::Vec3u& inner, std::uint32_t ghost);

// Σ stored voxels (with ghosts) / Σ inner voxels over every brick of every
// level: edge bricks are smaller, so this is at least the formula's value.
double ghost_overhead_measured(std::span<const brickfmt::LevelGeometry> levels, const brickfmt::Vec3u& inner,
                               std::uint32_t ghost);

struct DataError {
  double max_abs = 0;
  double psnr_db = 0;  // 20 log10(range / RMSE); +inf when equal
};
// `range`: the lossless data's max − min (PSNR's peak). NaNs at the same place agree.
DataError compare_data(std::span<const float> lossless, std::span<const float> lossy, double range);

// One measured setting as the recommendation sees it.
struct Candidate {
  std::string name;
  double file_bytes = 0;
  double render_ms = 0;  // steady per-frame time
};
struct Recommendation {
  std::optional<std::size_t> fastest_within_size;  // index into the candidates
  std::optional<std::size_t> smallest_within_time;
};
// Fastest render among files ≤ size_budget bytes; smallest file among renders ≤
// time_budget ms. Ties: the smaller file / the faster render, then the first.
Recommendation recommend(std::span<const Candidate> candidates, double size_budget, double time_budget);

// "300MiB" → bytes, "1.5x" → 1.5 × `reference`. nullopt when malformed.
std::optional<double> parse_budget(const std::string& text, double reference, bool is_size);

}  // namespace brickbench
