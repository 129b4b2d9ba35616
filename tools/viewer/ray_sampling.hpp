// Sampling and compositing shared by the guided and the reference renderer:
// the same positions, the same arithmetic, hence the same pixels where both
// sample level 0.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "raycaster.hpp"

namespace brickview::detail {

// A block of float voxels covering level voxels [o, o + n) per axis: a stored
// brick with its ghosts (o = inner origin − ghost), or a whole level (o = 0).
struct Grid {
  const float* v = nullptr;
  std::int64_t nx = 0, ny = 0, nz = 0;
  std::int64_t ox = 0, oy = 0, oz = 0;
};

// Trilinear at level voxel coordinates (x, y, z); indices clamp to the block
// (at volume borders that is the format's ghost rule: replicate the edge).
inline float trilinear(const Grid& g, double x, double y, double z) {
  // Index and weight along one axis. The weight comes from v itself, never
  // from v − o (which can round): a brick offset by o and the whole level
  // (o = 0) get bit-identical weights.
  auto axis = [](double v, std::int64_t o, std::int64_t n, std::int64_t& i0, std::int64_t& i1, float& w) {
    const double c = v - static_cast<double>(o);
    if (!(c > 0)) {  // at or before the block's first voxel (also NaN)
      i0 = i1 = 0;
      w = 0;
      return;
    }
    if (c >= static_cast<double>(n - 1)) {
      i0 = i1 = n - 1;
      w = 0;
      return;
    }
    std::int64_t vi = static_cast<std::int64_t>(v);  // floor without a libm call
    if (static_cast<double>(vi) > v) --vi;
    i0 = vi - o;
    i1 = i0 + 1 < n ? i0 + 1 : i0;
    w = static_cast<float>(v - static_cast<double>(vi));
  };
  std::int64_t x0, x1, y0, y1, z0, z1;
  float wx, wy, wz;
  axis(x, g.ox, g.nx, x0, x1, wx);
  axis(y, g.oy, g.ny, y0, y1, wy);
  axis(z, g.oz, g.nz, z0, z1, wz);
  const std::int64_t sy = g.nx, sz = g.nx * g.ny;
  auto at = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return g.v[i + j * sy + k * sz]; };
  // A zero weight or equal ends give the end itself: ±Inf next to a finite
  // voxel must not turn it into NaN (Inf × 0), and a block clamped at the
  // volume's edge must agree with a brick whose ghost replicates that edge.
  auto lerp = [](float a, float b, float w) { return (w == 0.f || a == b) ? a : a + (b - a) * w; };
  const float c00 = lerp(at(x0, y0, z0), at(x1, y0, z0), wx);
  const float c10 = lerp(at(x0, y1, z0), at(x1, y1, z0), wx);
  const float c01 = lerp(at(x0, y0, z1), at(x1, y0, z1), wx);
  const float c11 = lerp(at(x0, y1, z1), at(x1, y1, z1), wx);
  return lerp(lerp(c00, c10, wy), lerp(c01, c11, wy), wz);
}

// Level voxel coordinates of world point p.
inline void to_voxel(const LevelFrame& lf, const V3& p, double* v) {
  for (int a = 0; a < 3; ++a) v[a] = (p[a] - lf.origin[a]) * lf.inv_spacing[a];
}

// Phong with a headlight; two-sided.
inline void shade(const Grid& g, const LevelFrame& lf, const double* v, const V3& dir, float* rgb) {
  double grad[3];
  for (int a = 0; a < 3; ++a) {
    double lo[3] = {v[0], v[1], v[2]}, hi[3] = {v[0], v[1], v[2]};
    lo[a] -= 1;
    hi[a] += 1;
    grad[a] = (trilinear(g, hi[0], hi[1], hi[2]) - trilinear(g, lo[0], lo[1], lo[2])) * 0.5 * lf.inv_spacing[a];
  }
  const double len = std::sqrt(grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]);
  if (!(len > 1e-30)) return;  // flat: unshaded
  const double ndotl = std::abs((grad[0] * dir[0] + grad[1] * dir[1] + grad[2] * dir[2]) / len);
  const float diffuse = static_cast<float>(0.3 + 0.7 * ndotl);
  const float spec = static_cast<float>(0.25 * std::pow(ndotl, 32.0));
  for (int c = 0; c < 3; ++c) rgb[c] = std::min(1.f, rgb[c] * diffuse + spec);
}

// The running integral along one ray.
struct Accum {
  float rgba[4] = {0, 0, 0, 0};  // premultiplied
  float mip = -std::numeric_limits<float>::infinity();
  float prev = std::numeric_limits<float>::quiet_NaN();  // iso: the previous sample
  double prev_t = 0;
  std::uint32_t samples = 0;
  std::uint32_t skipped = 0;
  bool saturated = false;
};

// One sample at t (world point p, level voxel coordinates v). Returns true when the ray is done.
inline bool take_sample(Accum& acc, const Grid& g, const LevelFrame& lf, const double* v, const V3& eye, const V3& dir,
                        double t, const TransferFunction& tf, const RenderSettings& s) {
  const float value = trilinear(g, v[0], v[1], v[2]);
  ++acc.samples;
  switch (s.mode) {
    case RenderMode::kMip:
      if (value > acc.mip) acc.mip = value;  // NaN never wins
      return false;
    case RenderMode::kIso: {
      const float iso = static_cast<float>(s.iso);
      const bool crossed = acc.prev == acc.prev && value == value && ((acc.prev < iso) != (value < iso));
      if (!crossed) {
        acc.prev = value;
        acc.prev_t = t;
        return false;
      }
      const double w = (iso - acc.prev) / (value - acc.prev);
      const double th = acc.prev_t + (t - acc.prev_t) * w;
      double vh[3];
      to_voxel(lf, eye + dir * th, vh);
      const auto c = tf.lookup(iso);
      float rgb[3] = {c[0], c[1], c[2]};
      shade(g, lf, vh, dir, rgb);
      for (int k = 0; k < 3; ++k) acc.rgba[k] = rgb[k];
      acc.rgba[3] = 1;
      acc.saturated = true;
      return true;
    }
    case RenderMode::kDvr: {
      const auto c = tf.lookup(value);
      float a = c[3];
      if (a <= 0) return false;
      if (lf.ratio != 1.f) a = 1.f - std::pow(1.f - a, lf.ratio);
      float rgb[3] = {c[0], c[1], c[2]};
      if (s.shading) shade(g, lf, v, dir, rgb);
      const float w = (1.f - acc.rgba[3]) * a;
      for (int k = 0; k < 3; ++k) acc.rgba[k] += w * rgb[k];
      acc.rgba[3] += w;
      if (acc.rgba[3] >= s.early_termination) {
        acc.saturated = true;
        return true;
      }
      return false;
    }
  }
  return false;
}

// The pixel a finished (or displayed) integral shows over the background (black).
inline void resolve(const Accum& acc, const TransferFunction& tf, const RenderSettings& s, float* out) {
  if (s.mode == RenderMode::kMip) {
    if (acc.mip == -std::numeric_limits<float>::infinity()) {
      out[0] = out[1] = out[2] = 0;
      return;
    }
    const auto c = tf.lookup(acc.mip);
    for (int k = 0; k < 3; ++k) out[k] = c[k];
    return;
  }
  for (int k = 0; k < 3; ++k) out[k] = acc.rgba[k];
}

}  // namespace brickview::detail
