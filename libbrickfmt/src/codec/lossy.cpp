// zfp (fixed accuracy) and 8/16-bit quantisation of float bricks: format 1.2's lossy transforms.
#include "codec/lossy.hpp"

#include <zfp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <string>

namespace brickfmt::detail {
namespace {

struct ZfpStreamClose {
  void operator()(zfp_stream* z) const { zfp_stream_close(z); }
};
struct ZfpFieldFree {
  void operator()(zfp_field* f) const { zfp_field_free(f); }
};
struct BitstreamClose {
  void operator()(bitstream* s) const { stream_close(s); }
};
using ZfpStream = std::unique_ptr<zfp_stream, ZfpStreamClose>;
using ZfpField = std::unique_ptr<zfp_field, ZfpFieldFree>;
using Bitstream = std::unique_ptr<bitstream, BitstreamClose>;

bool is_float(VoxelType t) { return t == VoxelType::kF32 || t == VoxelType::kF64; }
zfp_type zfp_type_of(VoxelType t) { return t == VoxelType::kF32 ? zfp_type_float : zfp_type_double; }

// A component's field: the stored box, x fastest, with the voxel stride.
ZfpField make_field(const BrickShape& b, void* data) {
  ZfpField f(zfp_field_3d(data, zfp_type_of(b.type), b.dims[0], b.dims[1], b.dims[2]));
  if (f) {
    const std::ptrdiff_t c = b.components;
    const std::ptrdiff_t nx = static_cast<std::ptrdiff_t>(b.dims[0]), ny = static_cast<std::ptrdiff_t>(b.dims[1]);
    zfp_field_set_stride_3d(f.get(), c, c * nx, c * nx * ny);
  }
  return f;
}

// The most bytes a fixed-accuracy stream of this field can take, header included
// (it does not depend on the tolerance).
std::size_t zfp_max_bytes(const BrickShape& b) {
  ZfpStream z(zfp_stream_open(nullptr));
  ZfpField f = make_field(b, nullptr);
  if (!z || !f) return 0;
  zfp_stream_set_accuracy(z.get(), 1.0);
  return zfp_stream_maximum_size(z.get(), f.get());
}

// Word-aligned scratch for zfp's bit streams, which read and write 64-bit words.
std::vector<std::uint64_t>& zfp_scratch(std::size_t bytes) {
  thread_local std::vector<std::uint64_t> words;
  words.assign(bytes / 8 + 2, 0);
  return words;
}

void put_u32(std::vector<std::byte>* out, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) (*out)[at + i] = std::byte((v >> (8 * i)) & 0xFF);
}
std::uint32_t get_u32(const std::byte* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(std::to_integer<std::uint8_t>(p[i])) << (8 * i);
  return v;
}

template <class T>
double quantize_typed(const BrickShape& b, unsigned bits, const T* v, std::byte* out) {
  const std::uint32_t C = b.components;
  const std::uint64_t n = b.voxels();
  const double max_code = bits == 8 ? 255.0 : 65535.0;
  std::byte* codes = out + 16 * std::size_t{C};
  double worst = 0;
  for (std::uint32_t c = 0; c < C; ++c) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::uint64_t i = 0; i < n; ++i) {
      const double x = static_cast<double>(v[i * C + c]);
      if (!std::isfinite(x)) return -1;
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    const double range = hi - lo;
    if (!std::isfinite(range)) return -1;  // float64 values more than DBL_MAX apart
    const double scale = range / max_code;
    std::memcpy(out + 16 * c, &lo, 8);
    std::memcpy(out + 16 * c + 8, &scale, 8);
    worst = std::max(worst, scale / 2);
    for (std::uint64_t i = 0; i < n; ++i) {
      double q = scale > 0 ? std::nearbyint((static_cast<double>(v[i * C + c]) - lo) / scale) : 0.0;
      q = std::clamp(q, 0.0, max_code);
      const std::uint64_t at = (i * C + c) * (bits / 8);
      const auto code = static_cast<std::uint32_t>(q);
      codes[at] = std::byte(code & 0xFF);
      if (bits == 16) codes[at + 1] = std::byte(code >> 8);
    }
  }
  return worst;
}

template <class T>
Status dequantize_typed(const BrickShape& b, unsigned bits, const std::byte* in, T* out) {
  const std::uint32_t C = b.components;
  const std::uint64_t n = b.voxels();
  const std::byte* codes = in + 16 * std::size_t{C};
  for (std::uint32_t c = 0; c < C; ++c) {
    double offset, scale;
    std::memcpy(&offset, in + 16 * c, 8);
    std::memcpy(&scale, in + 16 * c + 8, 8);
    if (!std::isfinite(offset) || !std::isfinite(scale) || scale < 0) {
      return corrupt("quantised brick: component " + std::to_string(c) + " has a non-finite or negative scale/offset");
    }
    for (std::uint64_t i = 0; i < n; ++i) {
      const std::uint64_t at = (i * C + c) * (bits / 8);
      std::uint32_t q = std::to_integer<std::uint8_t>(codes[at]);
      if (bits == 16) q |= std::uint32_t(std::to_integer<std::uint8_t>(codes[at + 1])) << 8;
      const double step = static_cast<double>(q) * scale;  // rounded, then the sum rounded: no fused multiply-add
      out[i * C + c] = static_cast<T>(offset + step);
    }
  }
  return Status::ok();
}

template <class T>
double error_typed(const T* a, const T* d, std::size_t n) {
  long double worst = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(d[i])) return std::numeric_limits<double>::infinity();
    worst = std::max(worst, std::fabs(static_cast<long double>(d[i]) - static_cast<long double>(a[i])));
  }
  double r = static_cast<double>(worst);
  if (static_cast<long double>(r) < worst) r = std::nextafter(r, std::numeric_limits<double>::infinity());
  return r;
}

}  // namespace

Status zfp_encode(const BrickShape& b, double tolerance, std::span<const std::byte> raw, std::vector<std::byte>* out) {
  if (!is_float(b.type))
    return invalid_argument(std::string("zfp: voxel type ") + voxel_type_name(b.type) + " is not float32 or float64");
  if (!std::isfinite(tolerance) || !(tolerance > 0))
    return invalid_argument("zfp: the tolerance must be finite and > 0");
  if (raw.size() != b.raw_bytes()) return invalid_argument("zfp: raw size does not match the brick");
  const std::size_t scalar = voxel_type_size(b.type);
  const std::size_t max_bytes = zfp_max_bytes(b);
  if (max_bytes == 0) return out_of_memory("zfp: cannot create a stream");
  out->assign(4 * std::size_t{b.components}, std::byte{0});
  for (std::uint32_t c = 0; c < b.components; ++c) {
    ZfpStream z(zfp_stream_open(nullptr));
    // zfp reads the field through a non-const pointer but does not write it when compressing.
    ZfpField f = make_field(b, const_cast<std::byte*>(raw.data()) + c * scalar);
    std::vector<std::uint64_t>& words = zfp_scratch(max_bytes);
    Bitstream s(stream_open(words.data(), words.size() * 8));
    if (!z || !f || !s) return out_of_memory("zfp: cannot create a stream");
    zfp_stream_set_accuracy(z.get(), tolerance);
    zfp_stream_set_bit_stream(z.get(), s.get());
    zfp_stream_rewind(z.get());
    if (zfp_write_header(z.get(), f.get(), ZFP_HEADER_FULL) == 0)
      return internal_error("zfp: cannot write the stream header");
    const std::size_t n = zfp_compress(z.get(), f.get());
    if (n == 0 || n > max_bytes) return internal_error("zfp: compression failed");
    put_u32(out, 4 * std::size_t{c}, static_cast<std::uint32_t>(n));
    const auto* bytes = reinterpret_cast<const std::byte*>(words.data());
    out->insert(out->end(), bytes, bytes + n);
  }
  return Status::ok();
}

Status zfp_decode(const BrickShape& b, std::span<const std::byte> in, std::span<std::byte> out) {
  if (!is_float(b.type))
    return corrupt(std::string("zfp: voxel type ") + voxel_type_name(b.type) + " cannot be zfp-coded");
  if (out.size() != b.raw_bytes()) return invalid_argument("zfp: output size does not match the brick");
  const std::size_t C = b.components;
  if (in.size() < 4 * C) return corrupt("zfp: stored bytes shorter than the stream length table");
  std::uint64_t total = 4 * C;
  for (std::size_t c = 0; c < C; ++c) total += get_u32(in.data() + 4 * c);
  if (total != in.size()) {
    return corrupt("zfp: stream lengths add up to " + std::to_string(total) + " bytes, stored " +
                   std::to_string(in.size()));
  }
  const std::size_t max_bytes = zfp_max_bytes(b);
  if (max_bytes == 0) return out_of_memory("zfp: cannot create a stream");
  const std::size_t scalar = voxel_type_size(b.type);
  std::size_t at = 4 * C;
  for (std::size_t c = 0; c < C; ++c) {
    const std::size_t len = get_u32(in.data() + 4 * c);
    if (len > max_bytes) {
      return corrupt("zfp: component " + std::to_string(c) + " stream of " + std::to_string(len) +
                     " bytes exceeds zfp's maximum of " + std::to_string(max_bytes) + " for this brick");
    }
    // A zero-padded, word-aligned copy at zfp's maximum size: whatever the stream says,
    // the decoder cannot read outside it.
    std::vector<std::uint64_t>& words = zfp_scratch(max_bytes);
    if (len > 0) std::memcpy(words.data(), in.data() + at, len);
    at += len;
    ZfpStream z(zfp_stream_open(nullptr));
    ZfpField f(zfp_field_alloc());
    Bitstream s(stream_open(words.data(), words.size() * 8));
    if (!z || !f || !s) return out_of_memory("zfp: cannot create a stream");
    zfp_stream_set_bit_stream(z.get(), s.get());
    zfp_stream_rewind(z.get());
    const std::string what = "zfp: component " + std::to_string(c) + ": ";
    if (zfp_read_header(z.get(), f.get(), ZFP_HEADER_FULL) == 0) return corrupt(what + "not a zfp stream header");
    const std::size_t nx = f->nx, ny = f->ny, nz = f->nz, nw = f->nw;
    if (f->type != zfp_type_of(b.type) || nx != b.dims[0] || ny != b.dims[1] || nz != b.dims[2] || nw != 0) {
      return corrupt(what + "the header's type or extent differs from the brick's");
    }
    if (zfp_stream_compression_mode(z.get()) != zfp_mode_fixed_accuracy)
      return corrupt(what + "not in fixed-accuracy mode");
    const std::ptrdiff_t sc = static_cast<std::ptrdiff_t>(C);
    zfp_field_set_pointer(f.get(), out.data() + c * scalar);
    zfp_field_set_stride_3d(f.get(), sc, sc * static_cast<std::ptrdiff_t>(nx),
                            sc * static_cast<std::ptrdiff_t>(nx * ny));
    const std::size_t used = zfp_decompress(z.get(), f.get());
    if (used == 0) return corrupt(what + "decoding failed");
    if (used != len) {
      return corrupt(what + "the stream codes " + std::to_string(used) + " bytes, its length says " +
                     std::to_string(len));
    }
  }
  return Status::ok();
}

std::uint64_t quantized_bytes(const BrickShape& b, unsigned bits) {
  return 16 * std::uint64_t{b.components} + b.voxels() * b.components * (bits / 8);
}

double quantize(const BrickShape& b, unsigned bits, std::span<const std::byte> raw, std::span<std::byte> out) {
  if (!is_float(b.type) || (bits != 8 && bits != 16) || out.size() != quantized_bytes(b, bits)) return -1;
  if (b.type == VoxelType::kF32) return quantize_typed(b, bits, reinterpret_cast<const float*>(raw.data()), out.data());
  return quantize_typed(b, bits, reinterpret_cast<const double*>(raw.data()), out.data());
}

Status dequantize(const BrickShape& b, unsigned bits, std::span<const std::byte> in, std::span<std::byte> out) {
  if (!is_float(b.type))
    return corrupt(std::string("quantised brick of type ") + voxel_type_name(b.type) + " (float only)");
  if ((bits != 8 && bits != 16) || in.size() != quantized_bytes(b, bits) || out.size() != b.raw_bytes()) {
    return corrupt("quantised brick: " + std::to_string(in.size()) + " bytes do not match the brick");
  }
  if (b.type == VoxelType::kF32) return dequantize_typed(b, bits, in.data(), reinterpret_cast<float*>(out.data()));
  return dequantize_typed(b, bits, in.data(), reinterpret_cast<double*>(out.data()));
}

bool all_finite(VoxelType type, std::span<const std::byte> raw) {
  if (type == VoxelType::kF32) {
    const float* v = reinterpret_cast<const float*>(raw.data());
    return std::all_of(v, v + raw.size() / 4, [](float x) { return std::isfinite(x); });
  }
  if (type == VoxelType::kF64) {
    const double* v = reinterpret_cast<const double*>(raw.data());
    return std::all_of(v, v + raw.size() / 8, [](double x) { return std::isfinite(x); });
  }
  return true;
}

double measure_error(VoxelType type, std::span<const std::byte> original, std::span<const std::byte> decoded) {
  if (type == VoxelType::kF32) {
    return error_typed(reinterpret_cast<const float*>(original.data()), reinterpret_cast<const float*>(decoded.data()),
                       original.size() / 4);
  }
  if (type == VoxelType::kF64) {
    return error_typed(reinterpret_cast<const double*>(original.data()),
                       reinterpret_cast<const double*>(decoded.data()), original.size() / 8);
  }
  return std::memcmp(original.data(), decoded.data(), original.size()) == 0 ? 0.0
                                                                            : std::numeric_limits<double>::infinity();
}

}  // namespace brickfmt::detail
