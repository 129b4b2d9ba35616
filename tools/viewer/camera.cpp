#include "camera.hpp"

#include <algorithm>
#include <numbers>

namespace brickview {

Camera make_camera(const CameraSpec& spec, const V3& lo, const V3& hi) {
  const double rad = std::numbers::pi / 180;
  const V3 centre = (lo + hi) * 0.5;
  const double radius = std::max(1e-300, std::sqrt(dot(hi - lo, hi - lo)) * 0.5);
  Camera c;
  c.width = spec.width;
  c.height = spec.height;
  c.tan_half = std::tan(spec.fov_deg * rad / 2);
  // The sphere fits when its angular radius is the smaller half field of view.
  const double half = std::atan(c.tan_half * std::min(1.0, double(spec.width) / spec.height));
  const double fit = 1 / std::sin(half);
  const double dist = (spec.distance > 0 ? spec.distance : fit) * radius / spec.zoom;
  const double az = spec.azimuth_deg * rad, el = spec.elevation_deg * rad;
  const V3 offset{std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), std::sin(el)};
  c.eye = centre + offset * dist;
  c.forward = normalized(offset * -1.0);
  const V3 world_up = std::abs(c.forward[2]) > 0.999 ? V3{0, 1, 0} : V3{0, 0, 1};
  c.right = normalized(cross(c.forward, world_up));
  c.up = cross(c.right, c.forward);
  return c;
}

std::vector<CameraSpec> orbit_path(const CameraSpec& start, std::uint32_t n) {
  std::vector<CameraSpec> out(n, start);
  for (std::uint32_t i = 0; i < n; ++i) out[i].azimuth_deg = start.azimuth_deg + 360.0 * i / n;
  return out;
}

std::vector<CameraSpec> zoom_path(const CameraSpec& start, double zoom_to, std::uint32_t n) {
  std::vector<CameraSpec> out(n, start);
  for (std::uint32_t i = 1; i < n; ++i) out[i].zoom = start.zoom * std::pow(zoom_to / start.zoom, double(i) / (n - 1));
  return out;
}

}  // namespace brickview
