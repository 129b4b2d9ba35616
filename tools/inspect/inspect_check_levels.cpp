// --check-levels: recomputes every coarse level from level 0 by the filter's
// definition over each voxel's whole level-0 footprint (spec/FORMAT.md
// §Downsampling), independently of the builder's cascade, and compares; in a
// lossy file (format 1.2), within the error bounds the file records.
// Streams level 0 one brick row of slices at a time.
#include <cmath>
#include <cstring>
#include <limits>

#include "inspect_actions.hpp"

namespace brickinspect {
namespace {

using namespace brickfmt;
__extension__ typedef __int128 Int128;

template <class T>
bool is_nan_value(T v) {
  if constexpr (std::is_floating_point_v<T>)
    return std::isnan(v);
  else
    return false;
}

// Order key as the spec defines it (for min/max).
template <class T>
auto key_of(T v) {
  if constexpr (std::is_floating_point_v<T>) {
    using U = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
    U b;
    std::memcpy(&b, &v, sizeof b);
    const U sign = U(1) << (sizeof(U) * 8 - 1);
    return (b & sign) ? U(~b) : U(b | sign);
  } else if constexpr (std::is_signed_v<T>) {
    using U = std::make_unsigned_t<T>;
    return U(U(v) ^ (U(1) << (sizeof(U) * 8 - 1)));
  } else {
    return v;
  }
}

template <class T>
struct Acc {
  Int128 isum = 0;
  long double fsum = 0;
  std::uint64_t count = 0;
  T pick{};  // min / max / nearest
  bool have = false;
  bool nan_only = true;
  T first_nan{};
};

template <class T>
class LevelChecker {
 public:
  LevelChecker(const Reader& r, std::size_t k)
      : r_(r), k_(k), lv_(r.level(k)), comps_(r.description().volume.components) {
    // A lossy file: level 0 decodes within e0 of its lossless values and level k within
    // e_k of the cascade's; mean, min, max and nearest move by at most e0 when their
    // inputs do, so the file's level k lies within e_k + e0 of the definition applied
    // to the decoded level 0 (plus the roundings, allowed as two ulps).
    if (const auto& l = r.description().lossy) tolerance_ = l->level_max_abs_error.at(k) + l->level_max_abs_error.at(0);
    acc_.resize(lv_.dims[0] * lv_.dims[1] * comps_);
    expected_.resize(lv_.dims[0] * lv_.dims[1] * std::min<std::uint64_t>(r.description().brick_inner[2], lv_.dims[2]) *
                     comps_);
  }

  void add_plane(const T* plane, std::uint64_t z0) {
    const Vec3u& n0 = r_.description().volume.dims;
    const DownsampleFilter f = r_.description().downsample;
    for (std::uint64_t y = 0; y < n0[1]; ++y) {
      for (std::uint64_t x = 0; x < n0[0]; ++x) {
        const std::size_t o = ((y / lv_.factors[1]) * lv_.dims[0] + x / lv_.factors[0]) * comps_;
        for (std::uint32_t c = 0; c < comps_; ++c) {
          const T v = plane[(y * n0[0] + x) * comps_ + c];
          Acc<T>& a = acc_[o + c];
          ++a.count;
          if constexpr (std::is_floating_point_v<T>)
            a.fsum += static_cast<long double>(v);
          else
            a.isum += static_cast<Int128>(v);
          if (is_nan_value(v)) {
            if (a.nan_only && a.count == 1) a.first_nan = v;
            continue;
          }
          if (a.nan_only) {
            a.nan_only = false;
          }
          if (f == DownsampleFilter::kMin) {
            if (!a.have || key_of(v) < key_of(a.pick)) a.pick = v;
          }
          if (f == DownsampleFilter::kMax) {
            if (!a.have || key_of(v) > key_of(a.pick)) a.pick = v;
          }
          a.have = true;
        }
        (void)z0;
      }
    }
    // nearest: the footprint's first voxel, i.e. from the first slice, first row and column.
    if (f == DownsampleFilter::kNearest && z0 % lv_.factors[2] == 0) {
      for (std::uint64_t y = 0; y < lv_.dims[1]; ++y)
        for (std::uint64_t x = 0; x < lv_.dims[0]; ++x)
          for (std::uint32_t c = 0; c < comps_; ++c)
            acc_[(y * lv_.dims[0] + x) * comps_ + c].pick =
                plane[((y * lv_.factors[1]) * n0[0] + x * lv_.factors[0]) * comps_ + c];
    }
    const std::uint64_t zk = z0 / lv_.factors[2];
    if (z0 + 1 == std::min((zk + 1) * lv_.factors[2], n0[2])) finish_plane(zk);
  }

  std::uint64_t mismatches() const { return mismatches_; }
  std::uint64_t inexact_floats() const { return inexact_; }
  std::uint64_t within_lossy_bound() const { return within_bound_; }
  const std::string& first_problem() const { return first_; }
  std::uint64_t checked() const { return checked_; }

 private:
  T result(const Acc<T>& a) const {
    switch (r_.description().downsample) {
      case DownsampleFilter::kMean:
        if constexpr (std::is_floating_point_v<T>) {
          return static_cast<T>(a.fsum / static_cast<long double>(a.count));
        } else {
          const Int128 n = a.count;
          Int128 q = a.isum / n, rem = a.isum % n;
          if (rem < 0) {
            q -= 1;
            rem += n;
          }
          if (2 * rem > n || (2 * rem == n && (q % 2 != 0))) q += 1;
          return static_cast<T>(q);
        }
      default:
        return a.nan_only && r_.description().downsample != DownsampleFilter::kNearest ? a.first_nan : a.pick;
    }
  }

  void finish_plane(std::uint64_t zk) {
    const std::uint64_t bz = r_.description().brick_inner[2];
    const std::size_t plane = lv_.dims[0] * lv_.dims[1] * comps_;
    T* out = expected_.data() + (zk % bz) * plane;
    for (std::size_t i = 0; i < plane; ++i) {
      out[i] = result(acc_[i]);
      acc_[i] = Acc<T>{};
    }
    if (zk % bz == bz - 1 || zk + 1 == lv_.dims[2]) compare_slab(zk - zk % bz, zk + 1);
  }

  void compare_slab(std::uint64_t z0, std::uint64_t z1) {
    const Box box{{0, 0, z0}, {lv_.dims[0], lv_.dims[1], z1}};
    std::vector<std::byte> got(box.voxels() * comps_ * sizeof(T));
    if (Status s = r_.read_box(k_, box, got); !s) {
      if (first_.empty()) first_ = s.message();
      ++mismatches_;
      return;
    }
    const T* g = reinterpret_cast<const T*>(got.data());
    for (std::size_t i = 0; i < box.voxels() * comps_; ++i) {
      ++checked_;
      const T want = expected_[i], have = g[i];
      if (std::memcmp(&want, &have, sizeof(T)) == 0 || (is_nan_value(want) && is_nan_value(have))) continue;
      if constexpr (std::is_floating_point_v<T>) {
        // Float means are summed in double (float32) or long double (float64) in the
        // cascade's order; allow the last bit, and count it.
        if (std::nextafter(want, have) == have) {
          ++inexact_;
          continue;
        }
        if (tolerance_ >= 0) {
          const long double big =
              std::max(std::fabs(static_cast<long double>(want)), std::fabs(static_cast<long double>(have)));
          const long double ulp =
              static_cast<long double>(std::nextafter(static_cast<T>(big), std::numeric_limits<T>::infinity())) - big;
          if (std::fabs(static_cast<long double>(have) - static_cast<long double>(want)) <= tolerance_ + 2 * ulp) {
            ++within_bound_;
            continue;
          }
        }
      }
      if (mismatches_++ == 0) {
        const std::size_t v = i / comps_;
        const std::uint64_t x = v % lv_.dims[0], y = (v / lv_.dims[0]) % lv_.dims[1],
                            z = z0 + v / lv_.dims[0] / lv_.dims[1];
        first_ = "level " + std::to_string(k_) + " voxel (" + std::to_string(x) + "," + std::to_string(y) + "," +
                 std::to_string(z) + ") component " + std::to_string(i % comps_) + ": file has " +
                 std::to_string(static_cast<long double>(have)) + ", the definition gives " +
                 std::to_string(static_cast<long double>(want));
      }
    }
  }

  const Reader& r_;
  std::size_t k_;
  const LevelGeometry& lv_;
  std::uint32_t comps_;
  std::vector<Acc<T>> acc_;
  std::vector<T> expected_;
  std::uint64_t mismatches_ = 0, inexact_ = 0, checked_ = 0, within_bound_ = 0;
  long double tolerance_ = -1;  // < 0: an exact file
  std::string first_;
};

template <class T>
CheckLevelsResult check_typed(const Reader& r) {
  CheckLevelsResult res;
  std::vector<LevelChecker<T>> levels;
  for (std::size_t k = 1; k < r.level_count(); ++k) levels.emplace_back(r, k);
  const Vec3u& n0 = r.description().volume.dims;
  const std::uint32_t comps = r.description().volume.components;
  const std::uint64_t bz = r.description().brick_inner[2];
  std::vector<std::byte> slab;
  for (std::uint64_t z = 0; z < n0[2]; z += bz) {
    const Box box{{0, 0, z}, {n0[0], n0[1], std::min(z + bz, n0[2])}};
    slab.resize(box.voxels() * comps * sizeof(T));
    if (Status s = r.read_box(0, box, slab); !s) {
      res.problems.push_back(s.message());
      return res;
    }
    for (std::uint64_t p = box.lo[2]; p < box.hi[2]; ++p) {
      const T* plane = reinterpret_cast<const T*>(slab.data()) + (p - z) * n0[0] * n0[1] * comps;
      for (auto& l : levels) l.add_plane(plane, p);
    }
  }
  for (std::size_t i = 0; i < levels.size(); ++i) {
    res.voxels_checked += levels[i].checked();
    res.inexact_float_voxels += levels[i].inexact_floats();
    res.within_lossy_bound_voxels += levels[i].within_lossy_bound();
    if (levels[i].mismatches()) {
      res.problems.push_back(std::to_string(levels[i].mismatches()) +
                             " voxel(s) differ; first: " + levels[i].first_problem());
    }
  }
  return res;
}

}  // namespace

CheckLevelsResult check_levels(const Reader& r) {
  const DownsampleFilter f = r.description().downsample;
  if (f == DownsampleFilter::kMedian || f == DownsampleFilter::kMode) {
    CheckLevelsResult res;
    res.problems.push_back(std::string("the ") + downsample_filter_name(f) +
                           " filter is defined on the next finer level, not on level 0; nothing to check");
    res.not_applicable = true;
    return res;
  }
  switch (r.description().volume.type) {
    case VoxelType::kU8:
      return check_typed<std::uint8_t>(r);
    case VoxelType::kI8:
      return check_typed<std::int8_t>(r);
    case VoxelType::kU16:
      return check_typed<std::uint16_t>(r);
    case VoxelType::kI16:
      return check_typed<std::int16_t>(r);
    case VoxelType::kU32:
      return check_typed<std::uint32_t>(r);
    case VoxelType::kI32:
      return check_typed<std::int32_t>(r);
    case VoxelType::kU64:
      return check_typed<std::uint64_t>(r);
    case VoxelType::kI64:
      return check_typed<std::int64_t>(r);
    case VoxelType::kF32:
      return check_typed<float>(r);
    case VoxelType::kF64:
      return check_typed<double>(r);
  }
  return {};
}

}  // namespace brickinspect
