// A brick record's whole decode pipeline (library-internal), spec/FORMAT.md §8:
// codec → unshuffle (filter bit 0) → dequantise (filter bit 1 or 2) → raw bytes,
// or, for zfp (codec 5), the zfp decoder straight to raw bytes.
#pragma once

#include <cstdint>
#include <span>

#include "brickfmt/codec.hpp"
#include "brickfmt/status.hpp"
#include "codec/lossy.hpp"

namespace brickfmt::detail {

// 8 or 16 for a record whose filters quantise, else 0.
unsigned quantize_bits_of(std::uint8_t filters);
// The length the codec must decode to: the quantised payload, or the raw bytes.
std::uint64_t codec_output_bytes(const BrickShape& b, std::uint8_t filters);

// Decodes a stored (checksum-verified but otherwise untrusted) payload into exactly
// b.raw_bytes() bytes of `out`. corrupt: any stage rejects the bytes.
Status decode_payload(const BrickShape& b, CodecId codec, std::uint8_t filters, std::span<const std::byte> stored,
                      std::span<std::byte> out);

}  // namespace brickfmt::detail
