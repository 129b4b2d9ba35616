// Min/max of every small brick of one shape (inner size s, ghost g) over one
// level, computed separably as planes stream in: per plane, each row's x-ranges;
// then each small brick's y-range; then merged into the small-brick rows whose
// z-range holds the plane. One pass over every voxel (plus the ghost overlap of
// the x-ranges), whatever the shape. Strict comparisons in x, y, z order keep
// the spec's rules: NaN never wins, the earliest of equal values stays, and an
// all-NaN brick reports its first voxel.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <type_traits>
#include <vector>

#include "brickfmt/builder.hpp"
#include "brickfmt/format.hpp"

namespace brickfmt::detail {

template <class T>
class SubBrickAccumulator {
 public:
  SubBrickAccumulator(const Vec3u& dims, const SubBrickShape& shape, std::uint32_t comps, std::vector<BrickMinMax>* out)
      : dims_(dims),
        s_(shape.inner),
        g_(shape.ghost),
        comps_(comps),
        out_(out),
        grid_(brick_grid_for(dims, shape.inner)) {
    row_lo_.resize(dims[1] * grid_[0] * comps);
    row_hi_.resize(row_lo_.size());
    plane_lo_.resize(grid_[1] * grid_[0] * comps);
    plane_hi_.resize(plane_lo_.size());
  }

  void add_plane(const T* plane, std::uint64_t z) {
    const std::uint64_t nx = dims_[0], ny = dims_[1], gx = grid_[0], gy = grid_[1];
    // 1. per row y and small-brick column bx: min/max over the x-range with ghosts.
    for (std::uint64_t y = 0; y < ny; ++y) {
      const T* row = plane + y * nx * comps_;
      for (std::uint64_t bx = 0; bx < gx; ++bx) {
        const auto [x0, x1] = range(bx, 0);
        for (std::uint32_t c = 0; c < comps_; ++c) {
          T lo = kInit, hi = kInitHi;
          if (comps_ == 1) {
            for (std::uint64_t x = x0; x < x1; ++x) {
              lo = row[x] < lo ? row[x] : lo;
              hi = row[x] > hi ? row[x] : hi;
            }
          } else {
            for (std::uint64_t x = x0; x < x1; ++x) {
              const T v = row[x * comps_ + c];
              lo = v < lo ? v : lo;
              hi = v > hi ? v : hi;
            }
          }
          row_lo_[(y * gx + bx) * comps_ + c] = lo;
          row_hi_[(y * gx + bx) * comps_ + c] = hi;
        }
      }
    }
    // 2. per small brick (by, bx): over its y-range.
    for (std::uint64_t by = 0; by < gy; ++by) {
      const auto [y0, y1] = range(by, 1);
      for (std::uint64_t i = 0; i < gx * comps_; ++i) {
        T lo = kInit, hi = kInitHi;
        for (std::uint64_t y = y0; y < y1; ++y) {
          const T a = row_lo_[y * gx * comps_ + i], b = row_hi_[y * gx * comps_ + i];
          lo = a < lo ? a : lo;
          hi = b > hi ? b : hi;
        }
        plane_lo_[by * gx * comps_ + i] = lo;
        plane_hi_[by * gx * comps_ + i] = hi;
      }
    }
    // 3. into every small-brick row whose z-range holds z; finish rows that end here.
    const std::uint64_t first_row = z + 1 > g_ + s_[2] ? (z + 1 - g_ - s_[2] + s_[2] - 1) / s_[2] : 0;
    for (std::uint64_t l = first_row; l < grid_[2]; ++l) {
      const auto [z0, z1] = range(l, 2);
      if (z < z0) break;
      if (z >= z1) continue;
      Row& r = rows_[l];
      if (z == z0) {
        r.lo.assign(plane_lo_.size(), kInit);
        r.hi.assign(plane_hi_.size(), kInitHi);
        r.first.resize(plane_lo_.size());
        for (std::uint64_t by = 0; by < gy; ++by)
          for (std::uint64_t bx = 0; bx < gx; ++bx)
            for (std::uint32_t c = 0; c < comps_; ++c)
              r.first[(by * gx + bx) * comps_ + c] = plane[(range(by, 1).first * nx + range(bx, 0).first) * comps_ + c];
      }
      for (std::size_t i = 0; i < plane_lo_.size(); ++i) {
        r.lo[i] = plane_lo_[i] < r.lo[i] ? plane_lo_[i] : r.lo[i];
        r.hi[i] = plane_hi_[i] > r.hi[i] ? plane_hi_[i] : r.hi[i];
      }
      if (z + 1 == z1) {
        for (std::uint64_t b = 0; b < gx * gy; ++b) {
          BrickMinMax& m = (*out_)[l * gx * gy + b];
          for (std::uint32_t c = 0; c < comps_; ++c) {
            const std::size_t i = b * comps_ + c;
            const bool only_nan = r.lo[i] > r.hi[i];
            m.min[c] = ScalarBits::of(only_nan ? r.first[i] : r.lo[i]);
            m.max[c] = ScalarBits::of(only_nan ? r.first[i] : r.hi[i]);
          }
        }
        rows_.erase(l);
      }
    }
  }

 private:
  struct Row {
    std::vector<T> lo, hi, first;
  };
  static constexpr T kInit =
      std::is_floating_point_v<T> ? std::numeric_limits<T>::infinity() : std::numeric_limits<T>::max();
  static constexpr T kInitHi =
      std::is_floating_point_v<T> ? -std::numeric_limits<T>::infinity() : std::numeric_limits<T>::lowest();

  // The stored-box range of small brick `b` along `axis`, clamped to the level.
  std::pair<std::uint64_t, std::uint64_t> range(std::uint64_t b, int axis) const {
    const std::uint64_t lo = b * s_[axis];
    const std::uint64_t hi = std::min(lo + s_[axis], dims_[axis]);
    return {lo >= g_ ? lo - g_ : 0, std::min(hi + g_, dims_[axis])};
  }

  Vec3u dims_, s_;
  std::uint64_t g_;
  std::uint32_t comps_;
  std::vector<BrickMinMax>* out_;
  Vec3u grid_;
  std::vector<T> row_lo_, row_hi_, plane_lo_, plane_hi_;
  std::map<std::uint64_t, Row> rows_;
};

}  // namespace brickfmt::detail
