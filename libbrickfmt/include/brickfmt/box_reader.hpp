// Reading any box of any level — optionally every n-th voxel per axis — from a
// file's stored bricks or from a rebricked view's small bricks, decoding the
// bricks the box touches in parallel (oneTBB). This is what array front-ends
// (numpy slicing, dask chunks, a viewer's region of interest) read through.
//
//   brickfmt::StridedBox box{{x0, y0, z0}, {nx, ny, nz}, {1, 1, 1}};
//   std::vector<std::byte> out(box.voxels() * reader.description().volume.voxel_bytes());
//   auto s = brickfmt::read_strided_box(reader, /*level=*/1, box, out);
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "brickfmt/export.hpp"
#include "brickfmt/reader.hpp"
#include "brickfmt/rebrick.hpp"
#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"

namespace brickfmt {

// The voxels lo + i × step, 0 ≤ i < count, per axis (x, y, z) of one level.
struct StridedBox {
  Vec3u lo{0, 0, 0};
  Vec3u count{0, 0, 0};
  Vec3u step{1, 1, 1};
  std::uint64_t voxels() const { return product(count); }
};

struct BoxReadOptions {
  // 0: the calling thread and the workers of its oneTBB arena (all cores by
  // default); 1: the calling thread only; n: at most n threads.
  unsigned threads = 0;
};

// Reads `box` of level k into `out` (exactly box.voxels() × voxel bytes): x
// fastest, then y, then z, components interleaved, little-endian — a C-order
// array of shape (count z, count y, count x, components). Every brick the box
// touches is decoded once; a box inside one brick's stored box (its ghost shell
// included) decodes only that brick; constant bricks decode nothing; bricks a
// step skips entirely are not read. A zero count reads nothing.
// Errors: kInvalidArgument (level, a step of 0, a box reaching outside the
// level, the buffer size), those of read_brick (kIo, kCorrupt naming the
// brick and byte offset) — the error of the first failing brick in z, y, x order —
// and kOutOfMemory when a decoded brick cannot be allocated.
BRICKFMT_API Status read_strided_box(const Reader& reader, std::size_t k, const StridedBox& box,
                                     std::span<std::byte> out, const BoxReadOptions& options = {});

// The same over a rebricked view: the box is assembled from the view's small
// bricks (which equal those of a native conversion at that size).
BRICKFMT_API Status read_strided_box(const RebrickedView& view, std::size_t k, const StridedBox& box,
                                     std::span<std::byte> out, const BoxReadOptions& options = {});

}  // namespace brickfmt
