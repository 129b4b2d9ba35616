#include "codec/payload.hpp"

#include <vector>

#include "codec/codec.hpp"

namespace brickfmt::detail {

unsigned quantize_bits_of(std::uint8_t filters) {
  if (filters & kFilterQuantize8) return 8;
  if (filters & kFilterQuantize16) return 16;
  return 0;
}

std::uint64_t codec_output_bytes(const BrickShape& b, std::uint8_t filters) {
  const unsigned bits = quantize_bits_of(filters);
  return bits ? quantized_bytes(b, bits) : b.raw_bytes();
}

Status decode_payload(const BrickShape& b, CodecId codec, std::uint8_t filters, std::span<const std::byte> stored,
                      std::span<std::byte> out) {
  if (out.size() != b.raw_bytes()) return invalid_argument("decode buffer does not match the brick");
  if (codec == CodecId::kZfp) {
    if (filters != 0) return corrupt("zfp brick with filter bits set");
    return zfp_decode(b, stored, out);
  }
  const unsigned bits = quantize_bits_of(filters);
  const std::size_t elem = bits ? bits / 8 : voxel_type_size(b.type);
  const bool shuffled = (filters & kFilterShuffle) != 0;
  if (!bits && !shuffled) return decompress(codec, stored, out);  // the common case: straight into `out`
  // Thread-local scratch: many threads decode at once without sharing buffers.
  thread_local std::vector<std::byte> decoded, unshuffled;
  decoded.resize(codec_output_bytes(b, filters));
  BRICKFMT_RETURN_IF_ERROR(decompress(codec, stored, decoded));
  std::span<std::byte> filtered(decoded);
  if (shuffled) {
    std::span<std::byte> dst = bits ? (unshuffled.resize(decoded.size()), std::span<std::byte>(unshuffled)) : out;
    unshuffle_bytes(decoded, dst, elem);
    filtered = dst;
  }
  if (bits) return dequantize(b, bits, filtered, out);
  return Status::ok();
}

}  // namespace brickfmt::detail
