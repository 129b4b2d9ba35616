// The synthetic volumes' value functions: pure, deterministic functions of the
// voxel position, so any slab of any size can be generated on its own.
//
//   fill_synthetic_row(SyntheticKind::kSphere, VoxelType::kU16, dims, y, z, row_bytes);
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "brickfmt/types.hpp"

namespace brickconv::detail {

enum class SyntheticKind {
  kRamp,        // value = x + y*X + z*X*Y, wrapped to the type (floats: rounded)
  kNoise,       // a 64-bit hash of the index: incompressible, for worst-case benchmarks
  kSphere,      // 1 at the centre falling linearly to 0 at the inscribed ellipsoid, 0 outside
  kMandelbulb,  // power-8 Mandelbulb over [-1.2, 1.2]^3, smooth escape-time, 0 in empty space
  kCt,          // a CT-like torso phantom in Hounsfield-style units with scanner noise
};

std::optional<SyntheticKind> parse_synthetic_kind(std::string_view name);
const char* synthetic_kind_name(SyntheticKind kind);

// Writes row (y, z) of the volume: dims[0] values of `type`, native byte order.
void fill_synthetic_row(SyntheticKind kind, brickfmt::VoxelType type, const brickfmt::Vec3u& dims, std::uint64_t y,
                        std::uint64_t z, std::span<std::byte> row);

// Exposed for tests: the Mandelbulb's unit value at a point of [-1.2, 1.2]^3.
double mandelbulb_value(double x, double y, double z);

}  // namespace brickconv::detail
