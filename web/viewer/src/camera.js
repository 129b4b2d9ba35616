// The camera of brick-view (spec/RENDERING.md §1, tools/viewer/camera.cpp): a
// perspective pinhole orbiting the volume box's centre. Azimuth about the
// volume's z axis, elevation above its xy plane, distance in bounding-sphere
// radii (0: the sphere just fills the smaller field of view) divided by zoom.
// Everything in double, as brick-view computes it; the shader gets the result.

export const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
export const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
export const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
export const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
export const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
export const normalized = (a) => scale(a, 1 / Math.sqrt(dot(a, a)));

export const DEFAULT_CAMERA = Object.freeze({
  azimuth: 30, // degrees
  elevation: 20,
  distance: 0, // bounding-sphere radii; 0 = fit
  zoom: 1, // divides the distance
  fov: 30, // vertical field of view, degrees
  width: 256,
  height: 256,
});

// The camera for a volume whose world box is [lo, hi]: eye, forward, right, up,
// tanHalf (tan of half the vertical field of view), width, height.
export function makeCamera(spec, lo, hi) {
  const rad = Math.PI / 180;
  const centre = scale(add(lo, hi), 0.5);
  const d = sub(hi, lo);
  const radius = Math.max(1e-300, Math.sqrt(dot(d, d)) * 0.5);
  const tanHalf = Math.tan((spec.fov * rad) / 2);
  const half = Math.atan(tanHalf * Math.min(1, spec.width / spec.height));
  const fit = 1 / Math.sin(half);
  const dist = ((spec.distance > 0 ? spec.distance : fit) * radius) / spec.zoom;
  const az = spec.azimuth * rad;
  const el = spec.elevation * rad;
  const offset = [Math.cos(el) * Math.sin(az), -Math.cos(el) * Math.cos(az), Math.sin(el)];
  const eye = add(centre, scale(offset, dist));
  const forward = normalized(scale(offset, -1));
  const worldUp = Math.abs(forward[2]) > 0.999 ? [0, 1, 0] : [0, 0, 1];
  const right = normalized(cross(forward, worldUp));
  const up = cross(right, forward);
  return { eye, forward, right, up, tanHalf, width: spec.width, height: spec.height, centre, radius, dist };
}

// The unit direction through image point (px, py), in pixels from the top-left corner.
export function rayDirection(cam, px, py) {
  const sx = ((((2 * px) / cam.width - 1) * cam.tanHalf) * cam.width) / cam.height; // camera.hpp's order
  const sy = (1 - (2 * py) / cam.height) * cam.tanHalf;
  return normalized(add(cam.forward, add(scale(cam.right, sx), scale(cam.up, sy))));
}

// World units one pixel covers per unit of distance along a ray.
export function pixelAngle(cam) {
  return (2 * cam.tanHalf) / cam.height;
}
