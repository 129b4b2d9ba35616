// Internal to brickfmt_layout: one writer per curve, dispatched by make_brick_order.
//
// Each writer fills `out` (already sized to gx*gy*gz, every extent >= 1) with the
// scanline indices x + gx*(y + gy*z) of all bricks, each exactly once, in curve order.
// Keeping allocation and the empty/overflow checks in brick_order.cpp means every writer
// can assume a valid, non-empty grid.
#pragma once

#include <array>
#include <cstdint>
#include <span>

namespace brickfmt::layout_detail {

using Grid = std::array<std::uint64_t, 3>;

void write_scanline_order(std::span<std::uint64_t> out);
void write_morton_order(const Grid& grid, std::span<std::uint64_t> out);
void write_hilbert_order(const Grid& grid, std::span<std::uint64_t> out);
void write_random_order(std::uint64_t seed, std::span<std::uint64_t> out);

// The splitmix64 step that drives kRandom; exposed so the shuffle and its spec agree.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    state += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
};

}  // namespace brickfmt::layout_detail
