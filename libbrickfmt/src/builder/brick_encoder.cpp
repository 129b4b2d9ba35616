#include "builder/brick_encoder.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "codec/checksum.hpp"
#include "format/scalar_traits.hpp"

namespace brickfmt::detail {
namespace {

std::uint64_t clamp_index(std::int64_t i, std::uint64_t n) {
  if (i < 0) return 0;
  if (static_cast<std::uint64_t>(i) >= n) return n - 1;
  return static_cast<std::uint64_t>(i);
}

// Adds the inner voxels of one row to the histogram. Two interleaved 32-bit
// tables: smooth data puts neighbours in the same bin, and alternating tables
// breaks the store-to-load chain on that bin.
template <class T>
void histogram_row(const T* v, std::uint64_t n, std::uint32_t* h0, std::uint32_t* h1, std::uint64_t* nans) {
  std::uint64_t x = 0;
  for (; x + 1 < n; x += 2) {
    if (is_nan(v[x]))
      ++*nans;
    else
      ++h0[histogram_bin(v[x])];
    if (is_nan(v[x + 1]))
      ++*nans;
    else
      ++h1[histogram_bin(v[x + 1])];
  }
  if (x < n) {
    if (is_nan(v[x]))
      ++*nans;
    else
      ++h0[histogram_bin(v[x])];
  }
}

// min/max of a contiguous run; NaNs never win a comparison, so they are ignored.
template <class T>
void min_max_row(const T* v, std::uint64_t n, T* lo, T* hi) {
  T l = *lo, h = *hi;
  for (std::uint64_t x = 0; x < n; ++x) {
    l = v[x] < l ? v[x] : l;
    h = v[x] > h ? v[x] : h;
  }
  *lo = l;
  *hi = h;
}

// Min/max per component over the whole stored box (NaNs ignored; among equal
// values such as -0 and +0 the earliest in storage order wins), and the
// histogram of the inner voxels.
template <class T>
void brick_statistics(const T* data, const Vec3u& stored, std::uint32_t comps, std::uint32_t g, EncodeScratch& scratch,
                      BrickRecord* record) {
  T lo[4], hi[4];
  for (std::uint32_t c = 0; c < comps; ++c) {
    if constexpr (std::is_floating_point_v<T>) {
      lo[c] = std::numeric_limits<T>::infinity();
      hi[c] = -std::numeric_limits<T>::infinity();
    } else {
      lo[c] = std::numeric_limits<T>::max();
      hi[c] = std::numeric_limits<T>::lowest();
    }
  }
  const std::uint32_t bins = sizeof(T) == 1 ? 256 : 65536;
  const std::uint64_t sx = stored[0], sy = stored[1], sz = stored[2];
  std::vector<T> column;  // one component of a row, for multi-component voxels
  for (std::uint64_t z = 0; z < sz; ++z) {
    const bool z_inner = z >= g && z < sz - g;
    for (std::uint64_t y = 0; y < sy; ++y) {
      const bool row_inner = z_inner && y >= g && y < sy - g;
      const T* row = data + (z * sy + y) * sx * comps;
      for (std::uint32_t c = 0; c < comps; ++c) {
        const T* v = row;
        if (comps > 1) {
          column.resize(sx);
          for (std::uint64_t x = 0; x < sx; ++x) column[x] = row[x * comps + c];
          v = column.data();
        }
        min_max_row(v, sx, &lo[c], &hi[c]);
        if (row_inner) {
          std::uint32_t* h0 = scratch.hist32.data() + std::size_t{2 * c} * bins;
          histogram_row(v + g, sx - 2 * g, h0, h0 + bins, &scratch.nan_counts[c]);
        }
      }
    }
  }
  for (std::uint32_t c = 0; c < comps; ++c) {
    const bool seen = !(lo[c] > hi[c]);
    if (!seen) lo[c] = hi[c] = data[c];  // only NaNs: keep the first NaN's bits
    record->min[c] = ScalarBits::of(lo[c]);
    record->max[c] = ScalarBits::of(hi[c]);
    if (!seen) continue;
    // Fold this brick's 32-bit counts into the thread's 64-bit histogram.
    std::uint32_t b0 = histogram_bin(lo[c]), b1 = histogram_bin(hi[c]);
    if constexpr (std::is_floating_point_v<T>) {
      // min/max compare -0 and +0 as equal, but they fall in different bins.
      if (lo[c] == 0) b0 = histogram_bin(T(-0.0));
      if (hi[c] == 0) b1 = histogram_bin(T(+0.0));
    }
    std::uint32_t* h0 = scratch.hist32.data() + std::size_t{2 * c} * bins;
    std::uint32_t* h1 = h0 + bins;
    std::uint64_t* h = scratch.histogram.data() + std::size_t{c} * bins;
    for (std::uint32_t b = b0; b <= b1; ++b) {
      h[b] += std::uint64_t{h0[b]} + h1[b];
      h0[b] = h1[b] = 0;
    }
    auto& t = scratch.touched[c];
    t.first = std::min(t.first, b0);
    t.second = std::max(t.second, b1);
  }
}

bool all_voxels_equal(const std::byte* data, std::size_t bytes, std::size_t voxel_bytes) {
  // Periodic with period voxel_bytes ⇔ every voxel equals the first.
  return bytes <= voxel_bytes || std::memcmp(data, data + voxel_bytes, bytes - voxel_bytes) == 0;
}

}  // namespace

void gather_brick(const EncodeSettings& s, const PlaneRing& ring, const Vec3u& level_dims, const Vec3u& pos,
                  std::byte* out) {
  const std::size_t vb = voxel_type_size(s.type) * s.components;
  const Box inner = brick_inner_box(level_dims, s.brick_inner, pos);
  const std::int64_t g = s.ghost;
  const Vec3u ext = inner.extent();
  const std::uint64_t sx = ext[0] + 2 * s.ghost, sy = ext[1] + 2 * s.ghost, sz = ext[2] + 2 * s.ghost;
  const std::uint64_t nx = level_dims[0];
  // x range [x0, x1) of the stored box; the part inside the volume is copied in one go.
  const std::int64_t x0 = static_cast<std::int64_t>(inner.lo[0]) - g;
  const std::uint64_t in_lo = clamp_index(x0, nx);
  const std::uint64_t in_hi = std::min<std::uint64_t>(inner.hi[0] + s.ghost, nx);
  const std::uint64_t left = static_cast<std::uint64_t>(static_cast<std::int64_t>(in_lo) - x0);
  const std::uint64_t middle = in_hi - in_lo;
  const std::uint64_t right = sx - left - middle;
  std::byte* dst = out;
  for (std::uint64_t z = 0; z < sz; ++z) {
    const std::uint64_t zz = clamp_index(static_cast<std::int64_t>(inner.lo[2] + z) - g, level_dims[2]);
    const std::byte* plane = ring.plane(zz);
    for (std::uint64_t y = 0; y < sy; ++y) {
      const std::uint64_t yy = clamp_index(static_cast<std::int64_t>(inner.lo[1] + y) - g, level_dims[1]);
      const std::byte* row = plane + yy * nx * vb;
      for (std::uint64_t i = 0; i < left; ++i, dst += vb) std::memcpy(dst, row + in_lo * vb, vb);
      std::memcpy(dst, row + in_lo * vb, middle * vb);
      dst += middle * vb;
      for (std::uint64_t i = 0; i < right; ++i, dst += vb) std::memcpy(dst, row + (in_hi - 1) * vb, vb);
    }
  }
}

namespace {

void statistics_of(const EncodeSettings& s, const std::byte* data, const Vec3u& stored, EncodeScratch& scratch,
                   BrickRecord* record) {
  dispatch_voxel_type(s.type, [&](auto t) {
    using T = decltype(t);
    brick_statistics<T>(reinterpret_cast<const T*>(data), stored, s.components, s.ghost, scratch, record);
  });
}

}  // namespace

Result<std::span<const std::byte>> encode_brick(const EncodeSettings& s, const PlaneRing& ring, const Vec3u& level_dims,
                                                const Vec3u& pos, EncodeScratch& scratch, BrickRecord* record,
                                                BrickLoss* loss) {
  const std::size_t scalar = voxel_type_size(s.type);
  const std::size_t vb = scalar * s.components;
  const Vec3u stored = brick_stored_dims(level_dims, s.brick_inner, s.ghost, pos);
  const std::size_t raw_bytes = product(stored) * vb;
  scratch.raw.resize(raw_bytes);
  gather_brick(s, ring, level_dims, pos, scratch.raw.data());

  *record = BrickRecord{};
  *loss = BrickLoss{};
  if (!all_voxels_equal(scratch.raw.data(), raw_bytes, vb)) {
    BRICKFMT_ASSIGN_OR_RETURN(const EncodedPayload e,
                              encode_payload(s, BrickShape{s.type, s.components, stored}, scratch.raw, scratch));
    record->codec = e.codec;
    record->codec_level = e.codec_level;
    record->filters = e.filters;
    *loss = e.loss;
    // Statistics of what a reader will decode: with lossy coding min/max bound the decoded voxels exactly.
    statistics_of(s, e.loss.lossy ? scratch.decoded.data() : scratch.raw.data(), stored, scratch, record);
    record->stored_bytes = e.bytes.size();
    record->checksum = checksum64(e.bytes);
    return e.bytes;
  }
  statistics_of(s, scratch.raw.data(), stored, scratch, record);
  // The exact bits of the one value (for floats, the min/max above may differ from
  // them only for -0.0 vs +0.0 or NaN payloads).
  for (std::uint32_t c = 0; c < s.components; ++c) {
    ScalarBits v;
    std::memcpy(v.bytes.data(), scratch.raw.data() + c * scalar, scalar);
    record->min[c] = record->max[c] = v;
  }
  record->flags = kBrickConstant;
  return std::span<const std::byte>{};
}

}  // namespace brickfmt::detail
