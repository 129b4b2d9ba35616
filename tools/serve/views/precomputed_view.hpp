// A .brick file seen as a Neuroglancer "precomputed" multiscale volume
// (neuroglancer src/datasource/precomputed/volume.md): one scale per level,
// key "<level>", chunk size = the file's inner brick size, raw encoding, so
// one chunk is exactly one brick without its ghosts (edge chunks truncated).
//
// Geometry. A level's voxel (i, j, k) has its centre at origin_k + index ×
// spacing_k (spec/FORMAT.md §6); every level's outer corner is the same point
// P = origin_0 − spacing_0 / 2, because origin_k − spacing_k / 2 = P for every
// factor. Neuroglancer puts the corner of voxel v of a scale at
// (voxel_offset + v) × resolution, with integer voxel_offset. So every scale
// gets voxel_offset [0, 0, 0] and resolution = the level's own stored spacing
// (converted to nm): all scales then line up exactly, and Neuroglancer's
// coordinates are the file's physical ones shifted by −P (recorded in
// info["brickfmt"]["physical_corner"]). P is generally not a whole number of
// voxels of every scale (for origin 0 it is half a level-0 voxel), so no
// integer voxel_offset could carry it.
//
// Types. Neuroglancer has uint8, int8, uint16, int16, uint32, int32, uint64
// and float32 (src/util/data_type.ts): those are served as stored. float64
// is served as float32 (rounded) with a warning in info; int64 as int32 when
// every stored value fits (exact, from the brick records' min/max), else as
// float32 with a warning.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "brickfmt/brick_cache.hpp"
#include "sharding.hpp"

namespace brickserve {

class PrecomputedView {
 public:
  explicit PrecomputedView(const brickfmt::Reader& reader);

  brickfmt::VoxelType served_type() const { return served_type_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  // The info document; `sharding` (one per level, or empty) for the static sharded export.
  nlohmann::json info(const std::vector<ShardingSpec>& sharding = {}) const;
  static std::string scale_key(std::size_t level) { return std::to_string(level); }
  // "<x0>-<x1>_<y0>-<y1>_<z0>-<z1>" of brick `pos` of `level`.
  std::string chunk_name(std::size_t level, const brickfmt::Vec3u& pos) const;
  // The brick a chunk name names in `level`, exactly as chunk_name writes it
  // (no signs, no leading zeros, the true edge extent); nullopt otherwise.
  std::optional<brickfmt::Vec3u> parse_chunk_name(std::size_t level, const std::string& name) const;
  // A scale key back to its level, or nullopt.
  std::optional<std::size_t> parse_scale_key(const std::string& key) const;
  brickfmt::Result<std::string> chunk(brickfmt::BrickCache& cache, std::size_t level, const brickfmt::Vec3u& pos) const;

 private:
  const brickfmt::Reader& reader_;
  brickfmt::VoxelType served_type_;
  std::vector<std::string> warnings_;
};

// Parses a base-10 unsigned integer exactly as std::to_string writes it.
std::optional<std::uint64_t> parse_canonical_uint(const std::string& s);

}  // namespace brickserve
