// Brick orders on disk: space-filling curves over a brick grid of any shape.
// Implemented by the brickfmt_layout target (layout/): pure, no I/O.
//
//   using brickfmt::Layout;
//   std::vector<std::uint64_t> order = brickfmt::make_brick_order(Layout::kHilbert, {7, 5, 3});
//   // order[k] is the scanline index x + gx*(y + gy*z) of the k-th brick on the curve.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "brickfmt/export.hpp"

namespace brickfmt {

// Pinned numeric IDs, written into files; never reuse one.
enum class Layout : std::uint8_t { kScanline = 0, kMorton = 1, kHilbert = 2, kRandom = 3 };

// "scanline", "morton", "hilbert", "random"; "unknown" for a value no enumerator names.
BRICKFMT_API const char* layout_name(Layout layout);
// The inverse of layout_name (exact, lower case); nullopt for any other string.
BRICKFMT_API std::optional<Layout> parse_layout(std::string_view name);

// Every brick of the grid exactly once, in curve order, as scanline indices.
// Costs O(bricks) time and memory for any shape (odd, prime, flat, 1x1xN).
//   kScanline  the identity.
//   kMorton    Z-order: the order of sorting bricks by their Morton code (bits interleaved
//              x, y, z from the lowest bit; a short axis contributes zero bits).
//   kHilbert   the generalized Hilbert curve gilbert3d (J. Cerveny) over the whole cuboid;
//              consecutive bricks are face neighbours when every extent is even; odd
//              extents leave a few short jumps (0.1-2% of steps, Manhattan distance <= 4).
//   kRandom    a Fisher-Yates shuffle of the scanline order driven by splitmix64(seed),
//              specified in spec/FORMAT.md so that any reader can reproduce it.
// `seed` only matters for kRandom.
// Returns an empty vector when an extent is zero, when gx*gy*gz overflows uint64, or for an
// unknown `layout` value. Precondition (the caller validates; no exceptions are thrown by
// this library's logic): the brick count fits in memory, else std::vector's own
// std::bad_alloc / std::length_error escapes.
BRICKFMT_API std::vector<std::uint64_t> make_brick_order(Layout layout, std::array<std::uint64_t, 3> grid,
                                                         std::uint64_t seed = 0);

}  // namespace brickfmt
