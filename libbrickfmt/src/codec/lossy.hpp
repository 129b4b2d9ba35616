// The lossy brick transforms of format 1.2 (library-internal): zfp in fixed-accuracy
// mode (codec 5) and quantisation of float voxels to 8- or 16-bit codes with a
// per-brick scale and offset (filter bits 1 and 2). Byte layouts: spec/FORMAT.md §8.5, §8.6.
//
// Both work on one brick's stored box of float32 or float64 voxels. The writer checks
// what it gets back (measure_error) and stores a brick losslessly when a transform
// cannot hold it (non-finite values, a missed tolerance, a range beyond float64).
//
//   detail::BrickShape b{VoxelType::kF32, 1, {66, 66, 66}};
//   BRICKFMT_RETURN_IF_ERROR(detail::zfp_encode(b, 1e-3, raw, &stored));
//   BRICKFMT_RETURN_IF_ERROR(detail::zfp_decode(b, stored, decoded));
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "brickfmt/payload.hpp"
#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"

namespace brickfmt::detail {

// What a brick's raw bytes hold: the stored box extent and the voxel description.
using BrickShape = PayloadShape;

// zfp: for each component, one zfp stream (full header, then the fixed-accuracy
// coded field of that component), preceded by a table of the C stream lengths (u32).
// invalid_argument: a non-float type or a tolerance that is not finite and > 0;
// internal_error: libzfp failed. `raw` must be finite (the caller checks).
Status zfp_encode(const BrickShape& b, double tolerance, std::span<const std::byte> raw, std::vector<std::byte>* out);
// Decodes untrusted stored bytes into exactly b.raw_bytes(). Never reads past `in`
// (streams are decoded from zero-padded copies sized by zfp's own maximum).
// corrupt: lengths, header (type, extent, mode), or a stream whose coded length differs.
Status zfp_decode(const BrickShape& b, std::span<const std::byte> in, std::span<std::byte> out);

// The quantised payload: per component f64 offset and f64 scale, then the codes
// (u8 or u16, little-endian), voxel order, components interleaved.
std::uint64_t quantized_bytes(const BrickShape& b, unsigned bits);
// Quantises `raw` into `out` (quantized_bytes long) and returns the largest scale/2,
// or a negative value when the brick cannot be quantised (a non-finite value or range).
double quantize(const BrickShape& b, unsigned bits, std::span<const std::byte> raw, std::span<std::byte> out);
// decoded = offset + code × scale in binary64 (two roundings), then rounded to the type.
// corrupt: a non-finite offset or scale, or a negative scale.
Status dequantize(const BrickShape& b, unsigned bits, std::span<const std::byte> in, std::span<std::byte> out);

// True when every scalar of a float brick is finite (integers: always).
bool all_finite(VoxelType type, std::span<const std::byte> raw);
// The largest |decoded − original| over all scalars, rounded up to a double;
// +inf when a decoded value is not finite.
double measure_error(VoxelType type, std::span<const std::byte> original, std::span<const std::byte> decoded);

}  // namespace brickfmt::detail
