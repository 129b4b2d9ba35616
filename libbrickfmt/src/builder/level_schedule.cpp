// The level schedule (spec/FORMAT.md §Levels): which axes each next level halves,
// and the whole pyramid down to the level that fits in one brick. A build policy,
// not part of what a reader needs: files store the schedule's result explicitly.
#include <cmath>

#include "brickfmt/geometry.hpp"

namespace brickfmt {

std::array<bool, 3> axes_to_halve(const Vec3u& dims, const Vec3d& spacing) {
  double finest = INFINITY;
  for (int a = 0; a < 3; ++a) {
    if (dims[a] > 1 && spacing[a] < finest) finest = spacing[a];
  }
  std::array<bool, 3> halve{false, false, false};
  // √2 is the geometric midpoint between "as fine" and "twice as coarse": halving
  // such an axis brings its spacing closer (in ratio) to the coarser axes.
  const double limit = finest * std::sqrt(2.0) * (1.0 + 1e-9);
  for (int a = 0; a < 3; ++a) halve[a] = dims[a] > 1 && spacing[a] <= limit;
  return halve;
}

std::vector<LevelGeometry> plan_levels(const Vec3u& dims, const Vec3d& spacing, const Vec3d& origin,
                                       const Vec3u& brick_inner) {
  std::vector<LevelGeometry> levels;
  LevelGeometry lv;
  lv.dims = dims;
  lv.spacing = spacing;
  lv.origin = origin;
  lv.brick_grid = brick_grid_for(dims, brick_inner);
  levels.push_back(lv);
  while (product(lv.brick_grid) > 1 && levels.size() < kMaxLevels) {
    const auto halve = axes_to_halve(lv.dims, lv.spacing);
    for (int a = 0; a < 3; ++a) {
      if (!halve[a]) continue;
      lv.dims[a] = ceil_div(lv.dims[a], 2);
      lv.factors[a] *= 2;
      lv.spacing[a] = spacing[a] * static_cast<double>(lv.factors[a]);
      lv.origin[a] = origin[a] + spacing[a] * (static_cast<double>(lv.factors[a]) - 1.0) / 2.0;
    }
    lv.brick_grid = brick_grid_for(lv.dims, brick_inner);
    levels.push_back(lv);
  }
  return levels;
}

}  // namespace brickfmt
