#include "synthetic_fields.hpp"

#include "brickfmt/voxel_dispatch.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <vector>

namespace brickconv::detail {

using brickfmt::VoxelType;

namespace {

struct KindName {
  const char* name;
  SyntheticKind kind;
};
constexpr KindName kKinds[] = {{"ramp", SyntheticKind::kRamp},
                               {"noise", SyntheticKind::kNoise},
                               {"sphere", SyntheticKind::kSphere},
                               {"mandelbulb", SyntheticKind::kMandelbulb},
                               {"ct", SyntheticKind::kCt}};

// splitmix64's finaliser: a strong, cheap, stateless 64-bit mix.
std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Uniform in [0, 1) from 53 hash bits.
double unit_hash(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

// Wraps the low bits of v into T (two's complement for signed types).
template <class T>
T from_bits(std::uint64_t v) {
  if constexpr (std::is_floating_point_v<T>) {
    return static_cast<T>(v);
  } else {
    using U = std::make_unsigned_t<T>;
    const U u = static_cast<U>(v);
    T t;
    std::memcpy(&t, &u, sizeof t);
    return t;
  }
}

// A value in [0, 1] scaled to T's full non-negative range (floats keep [0, 1]).
template <class T>
T from_unit(double t) {
  t = std::clamp(t, 0.0, 1.0);
  if constexpr (std::is_floating_point_v<T>) {
    return static_cast<T>(t);
  } else {
    if (t >= 1.0) return std::numeric_limits<T>::max();
    // For t < 1 the product stays below 2^bits, so the conversion is defined.
    return static_cast<T>(std::floor(t * static_cast<double>(std::numeric_limits<T>::max()) + 0.5));
  }
}

// Hounsfield units stored the way scanners store them: signed types as is,
// unsigned ones offset by +1024 (DICOM's common rescale intercept), 8-bit ones
// at 1/16 resolution.
template <class T>
T from_hu(double hu) {
  if constexpr (std::is_floating_point_v<T>) {
    return static_cast<T>(hu);
  } else if constexpr (sizeof(T) == 1) {
    const double v = std::is_signed_v<T> ? hu / 16.0 : (hu + 1024.0) / 16.0;
    return static_cast<T>(std::clamp(std::nearbyint(v), static_cast<double>(std::numeric_limits<T>::min()),
                                     static_cast<double>(std::numeric_limits<T>::max())));
  } else {
    const double v = std::is_signed_v<T> ? hu : hu + 1024.0;
    return static_cast<T>(std::clamp(std::nearbyint(v), static_cast<double>(std::numeric_limits<T>::min()), 65535.0));
  }
}

// Voxel centre mapped to [-1, 1] on each axis.
double normalised(std::uint64_t i, std::uint64_t n) {
  return n <= 1 ? 0.0 : (static_cast<double>(i) + 0.5) / static_cast<double>(n) * 2.0 - 1.0;
}

double sphere_value(double u, double v, double w) { return std::max(0.0, 1.0 - std::sqrt(u * u + v * v + w * w)); }

// Approximately normal noise (sum of three uniforms), deterministic per voxel.
double gauss_hash(std::uint64_t index) {
  const std::uint64_t h = mix64(index ^ 0x5eed5eed5eedull);
  const double a = static_cast<double>(h & 0x1fffff) * 0x1.0p-21;
  const double b = static_cast<double>((h >> 21) & 0x1fffff) * 0x1.0p-21;
  const double c = static_cast<double>(h >> 43) * 0x1.0p-21;
  return (a + b + c - 1.5) * 2.0;  // variance 3 * 1/12 * 4 = 1
}

bool inside_ellipse(double u, double v, double cu, double cv, double ru, double rv) {
  const double a = (u - cu) / ru, b = (v - cv) / rv;
  return a * a + b * b <= 1.0;
}

// A torso phantom in HU, axial slices along z: scan circle, body with a fat
// layer, two lungs with vessels, heart, spine, and ribs that come and go along z.
double ct_value(double u, double v, double w, std::uint64_t index) {
  if (u * u + v * v > 0.98 * 0.98) return -1024.0;  // outside the reconstructed circle: exact padding
  const double noise = gauss_hash(index);
  const double taper = 1.0 - 0.12 * w * w;  // the body narrows towards both ends
  const double bu = 0.80 * taper, bv = 0.58 * taper;
  if (!inside_ellipse(u, v, 0, 0.05, bu, bv)) return -1000.0 + 6.0 * noise;
  double hu;
  if (!inside_ellipse(u, v, 0, 0.05, bu - 0.05, bv - 0.05)) {
    hu = -100.0;  // subcutaneous fat
  } else if (inside_ellipse(u, v, 0, 0.05, bu - 0.07, bv - 0.07) &&
             !inside_ellipse(u, v, 0, 0.05, bu - 0.10, bv - 0.10) && std::sin(w * 40.0) > 0.4) {
    hu = 900.0;  // a rib
  } else if (inside_ellipse(u, v, 0.0, 0.40, 0.09, 0.08)) {
    hu = inside_ellipse(u, v, 0.0, 0.40, 0.065, 0.055) ? 250.0 : 1200.0;  // vertebra: marrow, cortex
  } else if (inside_ellipse(u, v, 0.08, -0.12, 0.20, 0.17)) {
    hu = 45.0;  // heart
  } else if (inside_ellipse(u, v, -0.36, 0.02, 0.24, 0.34 * taper) ||
             inside_ellipse(u, v, 0.38, 0.02, 0.22, 0.34 * taper)) {
    // Lung parenchyma with a vessel-like pattern.
    const double vessel = std::sin(u * 31.0 + std::sin(w * 7.0)) * std::sin(v * 27.0 + w * 5.0);
    hu = vessel > 0.85 ? 30.0 : -850.0;
  } else {
    hu = 40.0 + 10.0 * std::sin(u * 9.0) * std::cos(v * 7.0 + w * 3.0);  // soft tissue
  }
  return hu + 12.0 * noise;
}

template <class T>
void fill_row_typed(SyntheticKind kind, const brickfmt::Vec3u& dims, std::uint64_t y, std::uint64_t z, T* out);

// Writes T values straight into the caller's bytes when they are aligned for T,
// else through a temporary row (a caller may hand any byte span).
template <class T>
void fill_row_bytes(SyntheticKind kind, const brickfmt::Vec3u& dims, std::uint64_t y, std::uint64_t z,
                    std::span<std::byte> row) {
  if (reinterpret_cast<std::uintptr_t>(row.data()) % alignof(T) == 0) {
    fill_row_typed(kind, dims, y, z, reinterpret_cast<T*>(row.data()));
    return;
  }
  std::vector<T> tmp(dims[0]);
  fill_row_typed(kind, dims, y, z, tmp.data());
  std::memcpy(row.data(), tmp.data(), tmp.size() * sizeof(T));
}

template <class T>
void fill_row_typed(SyntheticKind kind, const brickfmt::Vec3u& dims, std::uint64_t y, std::uint64_t z, T* out) {
  const std::uint64_t row_start = (z * dims[1] + y) * dims[0];
  const double v = normalised(y, dims[1]), w = normalised(z, dims[2]);
  for (std::uint64_t x = 0; x < dims[0]; ++x) {
    const std::uint64_t index = row_start + x;
    switch (kind) {
      case SyntheticKind::kRamp:
        out[x] = from_bits<T>(index);
        break;
      case SyntheticKind::kNoise: {
        const std::uint64_t h = mix64(index);
        if constexpr (std::is_floating_point_v<T>)
          out[x] = static_cast<T>(unit_hash(h));
        else
          out[x] = from_bits<T>(h);
        break;
      }
      case SyntheticKind::kSphere:
        out[x] = from_unit<T>(sphere_value(normalised(x, dims[0]), v, w));
        break;
      case SyntheticKind::kMandelbulb:
        out[x] = from_unit<T>(mandelbulb_value(1.2 * normalised(x, dims[0]), 1.2 * v, 1.2 * w));
        break;
      case SyntheticKind::kCt:
        out[x] = from_hu<T>(ct_value(normalised(x, dims[0]), v, w, index));
        break;
    }
  }
}

}  // namespace

std::optional<SyntheticKind> parse_synthetic_kind(std::string_view name) {
  for (const auto& k : kKinds) {
    if (name == k.name) return k.kind;
  }
  return std::nullopt;
}

const char* synthetic_kind_name(SyntheticKind kind) {
  for (const auto& k : kKinds) {
    if (k.kind == kind) return k.name;
  }
  return "?";
}

double mandelbulb_value(double cx, double cy, double cz) {
  // z <- z^8 + c in spherical form (White and Nylander's power-8 bulb).
  constexpr int kMaxIterations = 16;
  constexpr double kBailout = 2.0;
  double x = cx, y = cy, z = cz;
  double r = std::sqrt(x * x + y * y + z * z);
  int n = 0;
  for (; n < kMaxIterations && r <= kBailout; ++n) {
    const double theta = std::acos(std::clamp(z / std::max(r, 1e-300), -1.0, 1.0)) * 8.0;
    const double phi = std::atan2(y, x) * 8.0;
    const double r8 = (r * r) * (r * r) * (r * r) * (r * r);
    x = r8 * std::sin(theta) * std::cos(phi) + cx;
    y = r8 * std::sin(theta) * std::sin(phi) + cy;
    z = r8 * std::cos(theta) + cz;
    r = std::sqrt(x * x + y * y + z * z);
  }
  if (r <= kBailout) return 1.0;  // bounded: inside the set
  // Smooth escape time; points that leave within three steps are empty space.
  const double mu = n + 1.0 - std::log(std::log(r) / std::log(kBailout)) / std::log(8.0);
  return std::clamp((mu - 3.0) / (kMaxIterations - 3.0), 0.0, 1.0) * 0.9;
}

void fill_synthetic_row(SyntheticKind kind, VoxelType type, const brickfmt::Vec3u& dims, std::uint64_t y,
                        std::uint64_t z, std::span<std::byte> row) {
  brickfmt::visit_voxel_type(type, [&](auto tag) { fill_row_bytes<decltype(tag)>(kind, dims, y, z, row); });
}

}  // namespace brickconv::detail
