#include "brickfmt/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace brickfmt {

Vec3u brick_grid_for(const Vec3u& dims, const Vec3u& brick_inner) {
  return {ceil_div(dims[0], brick_inner[0]), ceil_div(dims[1], brick_inner[1]), ceil_div(dims[2], brick_inner[2])};
}

Status validate_volume_geometry(const Vec3u& dims, const Vec3d& spacing, const Vec3d& origin) {
  static const char* kAxis[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    if (dims[a] == 0 || dims[a] > kMaxAxisExtent) {
      return invalid_argument(std::string("volume extent along ") + kAxis[a] + " is " + std::to_string(dims[a]) +
                              "; it must be 1.." + std::to_string(kMaxAxisExtent));
    }
    if (!(spacing[a] > 0.0) || !std::isfinite(spacing[a])) {
      return invalid_argument(std::string("spacing along ") + kAxis[a] + " must be positive and finite, got " +
                              std::to_string(spacing[a]));
    }
    if (!std::isfinite(origin[a])) {
      return invalid_argument(std::string("origin along ") + kAxis[a] + " must be finite");
    }
  }
  // Extents are below 2^40, so the products below cannot overflow before the checks.
  const long double voxels = static_cast<long double>(dims[0]) * static_cast<long double>(dims[1]) *
                             static_cast<long double>(dims[2]);  // rounded beyond 2^64, exact near the 2^52 limit
  if (voxels > static_cast<long double>(kMaxVoxels)) {
    return invalid_argument("volume has more than 2^52 voxels");
  }
  return Status::ok();
}

Status validate_brick_shape(const Vec3u& brick_inner, std::uint32_t ghost) {
  for (int a = 0; a < 3; ++a) {
    if (brick_inner[a] == 0 || brick_inner[a] > kMaxBrickInner) {
      return invalid_argument("brick inner size must be 1.." + std::to_string(kMaxBrickInner) + " per axis, got " +
                              std::to_string(brick_inner[a]));
    }
  }
  if (ghost > kMaxGhost) {
    return invalid_argument("ghost width must be 0.." + std::to_string(kMaxGhost) + ", got " + std::to_string(ghost));
  }
  const std::uint64_t stored =
      (brick_inner[0] + 2 * ghost) * (brick_inner[1] + 2 * ghost) * (brick_inner[2] + 2 * ghost);
  if (stored > kMaxBrickVoxels) {
    return invalid_argument("a brick with its ghost shell holds " + std::to_string(stored) + " voxels; the limit is " +
                            std::to_string(kMaxBrickVoxels));
  }
  return Status::ok();
}

Box brick_inner_box(const Vec3u& level_dims, const Vec3u& brick_inner, const Vec3u& pos) {
  Box b;
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = pos[a] * brick_inner[a];
    b.hi[a] = std::min(b.lo[a] + brick_inner[a], level_dims[a]);
  }
  return b;
}

Vec3u brick_stored_dims(const Vec3u& level_dims, const Vec3u& brick_inner, std::uint32_t ghost, const Vec3u& pos) {
  const Vec3u inner = brick_inner_box(level_dims, brick_inner, pos).extent();
  return {inner[0] + 2 * ghost, inner[1] + 2 * ghost, inner[2] + 2 * ghost};
}

}  // namespace brickfmt
