// What the library's fuzz targets share: the input conventions (fuzz/README.md)
// and the codec targets' decoding; the checks every target makes of a result and
// the allocation meter are fuzz_checks.hpp's.
//
// A codec target's input is an 8-byte header naming the brick, then the stored bytes:
//   byte 0 voxel type id (mod 10)   byte 1 components − 1 (mod 4)   bytes 2..4 stored-box extent − 1
//   byte 5 filter bits              byte 6 codec id (the quantised target)   byte 7 0
// The same header is what fuzz_seeds writes in front of real bricks' stored bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "brickfmt/memory_limits.hpp"
#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"
#include "codec/codec.hpp"
#include "codec/lossy.hpp"
#include "codec/payload.hpp"
#include "fuzz_checks.hpp"

namespace brickfmt_fuzz {

// Any decoded brick a target asks for is at most this big: a caller reading
// untrusted files sizes its buffers from the index, and refuses bricks above
// its own limit before allocating (reader.hpp). 4 MiB keeps the fuzzers fast.
inline constexpr std::uint64_t kMaxDecodedBytes = std::uint64_t{4} << 20;

// The brick a codec target decodes, from the 8-byte header above; false when the
// input is shorter than the header or the brick is above kMaxDecodedBytes.
struct BrickInput {
  brickfmt::detail::BrickShape shape;
  std::uint8_t filters = 0;
  std::uint8_t codec = 0;
  std::span<const std::byte> stored;
};
inline bool parse_brick_input(const std::uint8_t* data, std::size_t size, BrickInput* in) {
  if (size < 8) return false;
  in->shape.type = static_cast<brickfmt::VoxelType>(data[0] % brickfmt::kVoxelTypeCount);
  in->shape.components = 1u + data[1] % 4u;
  in->shape.dims = {1u + data[2], 1u + data[3], 1u + data[4]};
  in->filters = data[5];
  in->codec = data[6];
  in->stored = std::span<const std::byte>(reinterpret_cast<const std::byte*>(data) + 8, size - 8);
  return in->shape.raw_bytes() <= kMaxDecodedBytes;
}
// The header for a brick (the seed generator writes it before real stored bytes).
inline std::vector<std::byte> brick_input_header(const brickfmt::detail::BrickShape& b, std::uint8_t filters,
                                                 std::uint8_t codec) {
  const auto u8 = [](std::uint64_t v) { return std::byte(static_cast<std::uint8_t>(v)); };
  return {u8(static_cast<unsigned>(b.type)),
          u8(b.components - 1),
          u8(b.dims[0] - 1),
          u8(b.dims[1] - 1),
          u8(b.dims[2] - 1),
          u8(filters),
          u8(codec),
          std::byte{0}};
}

// The codec targets: decode the stored bytes as a brick of `codec` with the
// header's filter bits (masked); a lossless result must survive the codec again.
inline int fuzz_decode_brick(const std::uint8_t* data, std::size_t size, brickfmt::CodecId codec,
                             std::uint8_t filter_mask, bool float_only) {
  AllocMeter::install();
  BrickInput in;
  if (!parse_brick_input(data, size, &in)) return 0;
  if (float_only) in.shape.type = (data[0] & 1) ? brickfmt::VoxelType::kF64 : brickfmt::VoxelType::kF32;
  const std::uint8_t filters = in.filters & filter_mask;
  std::vector<std::byte> out(in.shape.raw_bytes());
  AllocMeter::start();
  const brickfmt::Status s = brickfmt::detail::decode_payload(in.shape, codec, filters, in.stored, out);
  AllocMeter::expect_at_most(brickfmt::brick_decode_memory_limit(in.stored.size(), out.size()), "decode_payload");
  check_error(s, "decode_payload");
  if (!s.is_ok() || brickfmt::codec_is_lossy(codec) || filters != 0 || out.size() > (64u << 10)) return 0;
  // The encoder on whatever the fuzzer made: compress, decompress, compare.
  const brickfmt::CodecSpec spec{codec, 0, 0};
  std::vector<std::byte> packed(brickfmt::detail::compress_bound(spec, out.size()));
  auto n = brickfmt::detail::compress(spec, out, packed);
  if (!n) fail("compress failed on decoded bytes: " + n.status().message());
  std::vector<std::byte> again(out.size());
  const brickfmt::Status back = brickfmt::detail::decompress(codec, std::span(packed).first(*n), again);
  if (!back.is_ok() || again != out) fail("compress/decompress round trip differs: " + back.message());
  return 0;
}

}  // namespace brickfmt_fuzz
