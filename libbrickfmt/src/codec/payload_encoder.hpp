// The encode side of a brick's payload pipeline (library-internal): a resolved codec
// chain applied to one brick's voxels — the lossy transform if the chain has one and
// the brick can hold it, then shuffle (kAuto: when a sample shrinks more that way), then
// the codec; the raw bytes (codec none, no filters) when coding does not shrink them.
// The builder runs it on every non-constant brick; brickfmt::encode_payload is the same
// function for callers of the public API. The decode side is payload.hpp.
//
//   detail::ChainSettings s = detail::chain_settings(resolved, VoxelType::kU16, 1);
//   detail::PayloadScratch scratch;  // reuse across bricks of one thread
//   BRICKFMT_ASSIGN_OR_RETURN(auto e, detail::encode_payload(s, {VoxelType::kU16, 1, dims}, raw, scratch));
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "brickfmt/codec.hpp"
#include "brickfmt/status.hpp"
#include "codec/lossy.hpp"

namespace brickfmt::detail {

// A resolved chain as the encoder runs it, for one voxel type.
struct ChainSettings {
  VoxelType type = VoxelType::kU8;
  std::uint32_t components = 1;
  CodecSpec codec;  // a lossless codec: the chain's, or (zfp) lz4 for the bricks zfp cannot hold
  ShuffleMode shuffle = ShuffleMode::kAuto;
  double zfp_accuracy = 0;     // > 0: zfp in fixed-accuracy mode first (format 1.2)
  unsigned quantize_bits = 0;  // 8 or 16: quantise, then `codec` (format 1.2)
  bool lossy() const { return zfp_accuracy > 0 || quantize_bits != 0; }
};
// `resolved` must come from resolve_codec_chain for `type`.
ChainSettings chain_settings(const CodecChain& resolved, VoxelType type, std::uint32_t components);

// What lossy coding did to one brick: 0 and 0 for a brick stored exactly.
struct BrickLoss {
  double max_abs_error = 0;  // measured over the whole stored box
  double nominal = 0;        // zfp: the tolerance; quantise: the largest scale/2
  bool lossy = false;
};

// Per-thread buffers, reused from brick to brick.
struct PayloadScratch {
  std::vector<std::byte> shuffled, compressed, sample;
  std::vector<std::byte> decoded, quantized, zfp;  // lossy coding: the decoded brick and the transforms' output
};

// What to store for a brick, as its record says it: codec, level and filter bits.
struct EncodedPayload {
  std::span<const std::byte> bytes;  // into the scratch or the input
  CodecId codec = CodecId::kNone;
  std::int8_t codec_level = 0;
  std::uint8_t filters = 0;  // FilterBits
  BrickLoss loss;            // loss.lossy: scratch.decoded holds the voxels a reader will decode
};

// Encodes `raw` (exactly shape.raw_bytes()). Bricks with a non-finite value, or that zfp
// cannot hold within its tolerance, are coded by the lossless part. Errors: those of the
// codecs and of zfp (kInternal, kOutOfMemory); kInvalidArgument for a size mismatch.
Result<EncodedPayload> encode_payload(const ChainSettings& s, const BrickShape& shape, std::span<const std::byte> raw,
                                      PayloadScratch& scratch);

}  // namespace brickfmt::detail
