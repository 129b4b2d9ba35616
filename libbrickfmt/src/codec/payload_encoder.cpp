// A resolved codec chain applied to one brick: lossy transform, shuffle, codec.
#include "codec/payload_encoder.hpp"

#include <algorithm>
#include <cmath>

#include "codec/codec.hpp"

namespace brickfmt::detail {
namespace {

// Compresses a sample from the middle of the brick both ways; true when the
// shuffled sample is smaller.
Result<bool> shuffle_helps(const ChainSettings& s, std::span<const std::byte> raw, std::size_t scalar,
                           PayloadScratch& scratch) {
  constexpr std::size_t kSample = 16384;
  const std::size_t unit = scalar * s.components;
  std::size_t n = std::min(raw.size(), kSample) / unit * unit;
  if (n == 0) return false;
  const std::size_t start = (raw.size() / 2 - std::min(raw.size() / 2, n / 2)) / unit * unit;
  const auto sample = raw.subspan(start, n);
  scratch.sample.resize(n + compress_bound(s.codec, n));
  auto shuffled = std::span(scratch.sample).first(n);
  auto out = std::span(scratch.sample).subspan(n);
  shuffle_bytes(sample, shuffled, scalar);
  BRICKFMT_ASSIGN_OR_RETURN(std::size_t plain_size, compress(s.codec, sample, out));
  BRICKFMT_ASSIGN_OR_RETURN(std::size_t shuffled_size, compress(s.codec, shuffled, out));
  return shuffled_size < plain_size;
}

// The lossless part of the chain: optional shuffle by `scalar`, then the codec; the
// input itself (codec none, no filters) when that does not shrink it.
Status compress_lossless(const ChainSettings& s, std::span<const std::byte> input, std::size_t scalar,
                         PayloadScratch& scratch, EncodedPayload* e) {
  const std::size_t bytes = input.size();
  e->bytes = input;
  if (s.codec.id == CodecId::kNone) return Status::ok();
  bool shuffle = false;
  if (scalar > 1 && s.shuffle != ShuffleMode::kOff) {
    if (s.shuffle == ShuffleMode::kOn) {
      shuffle = true;
    } else {
      BRICKFMT_ASSIGN_OR_RETURN(shuffle, shuffle_helps(s, input, scalar, scratch));
    }
  }
  if (shuffle) {
    scratch.shuffled.resize(bytes);
    shuffle_bytes(input, scratch.shuffled, scalar);
  }
  scratch.compressed.resize(compress_bound(s.codec, bytes));
  BRICKFMT_ASSIGN_OR_RETURN(
      std::size_t n,
      compress(s.codec, shuffle ? std::span<const std::byte>(scratch.shuffled) : input, scratch.compressed));
  if (n >= bytes) return Status::ok();
  e->codec = s.codec.id;
  e->codec_level = static_cast<std::int8_t>(s.codec.level);
  e->filters = shuffle ? kFilterShuffle : 0;
  e->bytes = std::span<const std::byte>(scratch.compressed).first(n);
  return Status::ok();
}

// Tries the chain's lossy transform. True when it holds the brick (e is filled and the
// decoded brick is in scratch.decoded); false means "store this brick exactly".
Result<bool> encode_lossy(const ChainSettings& s, const BrickShape& shape, std::span<const std::byte> raw,
                          PayloadScratch& scratch, EncodedPayload* e) {
  const std::size_t raw_bytes = raw.size();
  if (!all_finite(s.type, raw)) return false;  // NaN/±Inf: exact, spec §8.7
  scratch.decoded.resize(raw_bytes);
  if (s.zfp_accuracy > 0) {
    BRICKFMT_RETURN_IF_ERROR(zfp_encode(shape, s.zfp_accuracy, raw, &scratch.zfp));
    if (scratch.zfp.size() >= raw_bytes) return false;
    BRICKFMT_RETURN_IF_ERROR(zfp_decode(shape, scratch.zfp, scratch.decoded));
    const double err = measure_error(s.type, raw, scratch.decoded);
    if (!(err <= s.zfp_accuracy)) return false;  // zfp missed the tolerance: exact
    e->bytes = scratch.zfp;
    e->codec = CodecId::kZfp;
    e->codec_level = 0;
    e->filters = 0;
    e->loss = {err, s.zfp_accuracy, true};
    return true;
  }
  const std::uint64_t qbytes = quantized_bytes(shape, s.quantize_bits);
  if (qbytes >= raw_bytes) return false;
  scratch.quantized.resize(qbytes);
  const double half_step = quantize(shape, s.quantize_bits, raw, scratch.quantized);
  if (half_step < 0) return false;
  BRICKFMT_RETURN_IF_ERROR(dequantize(shape, s.quantize_bits, scratch.quantized, scratch.decoded));
  const double err = measure_error(s.type, raw, scratch.decoded);
  if (!std::isfinite(err)) return false;
  BRICKFMT_RETURN_IF_ERROR(compress_lossless(s, scratch.quantized, s.quantize_bits / 8, scratch, e));
  e->filters |= s.quantize_bits == 8 ? kFilterQuantize8 : kFilterQuantize16;
  e->loss = {err, half_step, true};
  return true;
}

}  // namespace

ChainSettings chain_settings(const CodecChain& resolved, VoxelType type, std::uint32_t components) {
  ChainSettings s;
  s.type = type;
  s.components = components;
  s.codec = resolved.codec;
  s.shuffle = resolved.shuffle();
  s.quantize_bits = resolved.quantize_bits();
  if (resolved.codec.id == CodecId::kZfp) {
    s.zfp_accuracy = resolved.codec.accuracy;
    s.codec = CodecSpec{CodecId::kLz4, default_codec_level(CodecId::kLz4)};  // bricks zfp cannot hold
  }
  return s;
}

Result<EncodedPayload> encode_payload(const ChainSettings& s, const BrickShape& shape, std::span<const std::byte> raw,
                                      PayloadScratch& scratch) {
  if (raw.size() != shape.raw_bytes()) return invalid_argument("encode: the voxels do not match the brick's shape");
  EncodedPayload e;
  if (s.lossy()) {
    BRICKFMT_ASSIGN_OR_RETURN(const bool held, encode_lossy(s, shape, raw, scratch, &e));
    if (held) return e;
    e = EncodedPayload{};
  }
  BRICKFMT_RETURN_IF_ERROR(compress_lossless(s, raw, voxel_type_size(s.type), scratch, &e));
  return e;
}

}  // namespace brickfmt::detail
