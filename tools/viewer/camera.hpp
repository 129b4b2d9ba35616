// A perspective camera orbiting the volume: azimuth about the volume's z axis,
// elevation above its xy plane, distance in bounding-sphere radii.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "brickfmt/types.hpp"

namespace brickview {

using V3 = std::array<double, 3>;
inline V3 operator+(const V3& a, const V3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline V3 operator-(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline V3 operator*(const V3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline V3 normalized(const V3& a) { return a * (1.0 / std::sqrt(dot(a, a))); }

struct CameraSpec {
  double azimuth_deg = 30;
  double elevation_deg = 20;
  double distance = 0;  // in bounding-sphere radii; 0 = the distance at which the sphere just fits the view
  double zoom = 1;      // divides the distance
  double fov_deg = 30;  // vertical field of view
  std::uint32_t width = 1920, height = 1080;
};

struct Camera {
  V3 eye{}, forward{}, right{}, up{};
  double tan_half = 0;  // tan(vertical fov / 2)
  std::uint32_t width = 0, height = 0;
  // The unit direction through image point (px, py), pixels from the top-left corner.
  V3 direction(double px, double py) const {
    const double sx = (2 * px / width - 1) * tan_half * width / height;
    const double sy = (1 - 2 * py / height) * tan_half;
    return normalized(forward + right * sx + up * sy);
  }
  // World units one pixel covers per unit of distance along a ray.
  double pixel_angle() const { return 2 * tan_half / height; }
};

// The camera for a volume whose world box is [lo, hi].
Camera make_camera(const CameraSpec& spec, const V3& lo, const V3& hi);

// Camera paths (brick-view --frames, brick-bench's rotation and zoom-in):
// `n` views of a full turn, azimuth start + 360° i / n;
std::vector<CameraSpec> orbit_path(const CameraSpec& start, std::uint32_t n);
// `n` views at start's azimuth, zoom from start's to `zoom_to` in geometric steps (n = 1: start).
std::vector<CameraSpec> zoom_path(const CameraSpec& start, double zoom_to, std::uint32_t n);

}  // namespace brickview
