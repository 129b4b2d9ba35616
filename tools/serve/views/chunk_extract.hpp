// One brick's inner box as the chunk of a web array format: ghosts cropped,
// components planar (each component's box in turn, x fastest within it —
// Neuroglancer's [x, y, z, channel] Fortran order and Zarr's C order over
// (c, z, y, x) are the same bytes), optionally converted to another scalar
// type and padded to a full chunk (Zarr v2 stores edge chunks whole).
#pragma once

#include <string>

#include "brickfmt/brick_cache.hpp"
#include "brickfmt/format.hpp"

namespace brickserve {

struct ChunkRequest {
  std::size_t level = 0;
  brickfmt::Vec3u brick{0, 0, 0};
  brickfmt::VoxelType out_type = brickfmt::VoxelType::kU8;  // the stored type, or a conversion below
  brickfmt::Vec3u out_dims{0, 0, 0};                        // ≥ the inner extent; the excess is zero-filled
};

// The conversions the views use: identity; float64 → float32 (round to
// nearest, |x| > FLT_MAX → ±Inf, NaN stays NaN); int64 → int32 (callers only
// ask when every value fits); int64/uint64 → float32 (rounded).
bool chunk_conversion_supported(brickfmt::VoxelType from, brickfmt::VoxelType to);

// The chunk's bytes, little-endian. Errors: those of BrickCache::get, and
// kInvalidArgument for a level or brick outside the file.
brickfmt::Result<std::string> extract_chunk(brickfmt::BrickCache& cache, const ChunkRequest& request);

// The inner (ghost-free) extent of a brick.
brickfmt::Vec3u inner_extent(const brickfmt::Reader& reader, std::size_t level, const brickfmt::Vec3u& brick);

}  // namespace brickserve
