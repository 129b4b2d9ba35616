// A .brick file seen as an OME-Zarr 0.4 image (OME-NGFF 0.4 "multiscales",
// on Zarr v2): a group with one array per level, "0" the finest.
//
// Arrays: shape (z, y, x), or (c, z, y, x) for several components (NGFF 0.4
// orders channel before space); C order; chunks = the inner brick size,
// clipped to the level's extent (so a coarse level smaller than a brick is
// one chunk of exactly its own size), and the whole c axis in one chunk, so a
// chunk is exactly one brick; dimension_separator "/" (the nested layout NGFF
// 0.4 prescribes): chunk "z/y/x" or "0/z/y/x"; no compressor (brick-serve
// gzips on the wire when asked; the static export may use gzip); fill_value
// 0; dtype as stored, little-endian ("|u1", "<i2", "<f8", ...) — Zarr has
// every type the format has. Edge chunks are stored whole (Zarr v2): the part
// outside the array is 0.
//
// Coordinates: per level, scale = the level's stored spacing and translation
// = its stored origin (the centre of voxel 0), both per spatial axis
// (1 and 0 for c). NGFF takes array indices to physical coordinates this
// way, with integer indices at voxel centres — the format's own convention,
// so the values are exact, with no half-voxel shifts.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "brickfmt/brick_cache.hpp"

namespace brickserve {

enum class ZarrCompressor { kNone, kGzip };

class ZarrView {
 public:
  ZarrView(const brickfmt::Reader& reader, std::string name);

  nlohmann::json zgroup() const { return {{"zarr_format", 2}}; }
  nlohmann::json zattrs() const;
  nlohmann::json zarray(std::size_t level, ZarrCompressor compressor = ZarrCompressor::kNone, int gzip_level = 1) const;
  nlohmann::json array_zattrs() const;  // xarray's _ARRAY_DIMENSIONS
  // Chunk key segments ("z","y","x" or "0","z","y","x") to the brick, or nullopt.
  std::optional<brickfmt::Vec3u> parse_chunk_key(std::size_t level, const std::vector<std::string>& key) const;
  std::string chunk_key(const brickfmt::Vec3u& pos) const;  // "z/y/x" or "0/z/y/x"
  brickfmt::Result<std::string> chunk(brickfmt::BrickCache& cache, std::size_t level, const brickfmt::Vec3u& pos) const;
  brickfmt::Vec3u chunk_dims(std::size_t level) const;  // x, y, z
  std::size_t rank() const { return components_ > 1 ? 4 : 3; }

 private:
  const brickfmt::Reader& reader_;
  std::string name_;
  std::uint32_t components_;
};

// "|u1", "<i2", "<f8", ...
std::string zarr_dtype(brickfmt::VoxelType t);

}  // namespace brickserve
