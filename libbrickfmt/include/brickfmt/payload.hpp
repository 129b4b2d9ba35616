// One brick's stored bytes without a file: what the builder stores for a brick's voxels
// under a codec chain, and the decoder for stored bytes a caller fetched itself — with
// Reader::read_stored_bytes, or over the network from the offsets a BrickRecord gives.
// The Reader decodes through exactly these.
//
//   brickfmt::PayloadShape shape{brickfmt::VoxelType::kU16, 1, {66, 66, 66}};  // a stored box
//   auto e = brickfmt::encode_payload(chain, shape, voxels);                     // Result<EncodedPayload>
//   std::vector<std::byte> back(shape.raw_bytes());
//   auto s = brickfmt::decode_payload(shape, e->codec, e->filters, e->bytes, back);
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "brickfmt/codec.hpp"
#include "brickfmt/export.hpp"
#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"

namespace brickfmt {

// The voxels a payload holds: a brick's stored box (inner voxels and ghosts), x fastest,
// components interleaved, little-endian.
struct PayloadShape {
  VoxelType type = VoxelType::kU8;
  std::uint32_t components = 1;  // 1..4
  Vec3u dims{1, 1, 1};
  std::uint64_t voxels() const { return product(dims); }
  std::uint64_t raw_bytes() const { return voxels() * components * voxel_type_size(type); }
};

// The stored bytes and what a BrickRecord records about them.
struct EncodedPayload {
  std::vector<std::byte> bytes;
  CodecId codec = CodecId::kNone;  // kNone: the raw voxels (coding did not shrink them)
  std::int8_t codec_level = 0;
  std::uint8_t filters = 0;    // FilterBits
  std::uint64_t checksum = 0;  // payload_checksum(bytes)
  bool lossy = false;          // coded lossily (else stored exactly)
  double max_abs_error = 0;    // lossy: the largest |decoded − input| of any voxel (measured)
};

// Codes voxels as the builder codes a brick's stored box (the builder stores a brick of
// one value as no payload at all and records the value instead; this codes whatever it is
// given). The chain is resolved for the shape's type first (resolve_codec_chain).
// Errors: kInvalidArgument (the chain does not resolve for this type; `raw` is not
// shape.raw_bytes() long; components outside 1..4), kInternal (a codec library failed).
BRICKFMT_API Result<EncodedPayload> encode_payload(const CodecChain& chain, const PayloadShape& shape,
                                                   std::span<const std::byte> raw);

// Decodes stored bytes with a record's codec and filter bits into exactly
// shape.raw_bytes() bytes of `out`. The bytes are untrusted: nothing is read or written
// outside the two spans. It does not verify the checksum (payload_checksum does).
// Errors: kCorrupt (any stage rejects the bytes; the message says which),
// kInvalidArgument (`out` is not shape.raw_bytes() long).
BRICKFMT_API Status decode_payload(const PayloadShape& shape, CodecId codec, std::uint8_t filters,
                                   std::span<const std::byte> stored, std::span<std::byte> out);

// XXH3-64 with seed 0 (spec/FORMAT.md): the checksum a BrickRecord holds for its stored bytes.
BRICKFMT_API std::uint64_t payload_checksum(std::span<const std::byte> stored);

}  // namespace brickfmt
