// The codec chain as a value: shuffle modes by name, and resolve_codec_chain, which
// fills the defaults and checks a chain once for a voxel type.
#include <string>

#include "brickfmt/codec.hpp"
#include "codec/codec.hpp"

namespace brickfmt {
namespace {

constexpr ShuffleMode kShuffleModes[] = {ShuffleMode::kAuto, ShuffleMode::kOn, ShuffleMode::kOff};

}  // namespace

const char* shuffle_mode_name(ShuffleMode mode) {
  switch (mode) {
    case ShuffleMode::kAuto:
      return "auto";
    case ShuffleMode::kOn:
      return "on";
    case ShuffleMode::kOff:
      return "off";
  }
  return "unknown";
}

std::optional<ShuffleMode> parse_shuffle_mode(std::string_view text) {
  for (ShuffleMode m : kShuffleModes) {
    if (text == shuffle_mode_name(m)) return m;
  }
  return std::nullopt;
}

CodecChain make_codec_chain(const CodecSpec& codec, ShuffleMode shuffle, std::uint32_t quantize_bits) {
  CodecChain chain;
  chain.codec = codec;
  chain.filters.clear();
  if (quantize_bits != 0) chain.filters.emplace_back(QuantizeFilter{quantize_bits});
  chain.filters.emplace_back(ShuffleFilter{shuffle});
  return chain;
}

Result<CodecChain> resolve_codec_chain(const CodecChain& chain, VoxelType type) {
  int quantizers = 0, shufflers = 0;
  for (const CodecFilter& f : chain.filters) {
    if (std::holds_alternative<QuantizeFilter>(f)) {
      if (shufflers > 0) return invalid_argument("codec chain: quantize must come before shuffle (the format's order)");
      ++quantizers;
    } else {
      ++shufflers;
    }
  }
  if (quantizers > 1 || shufflers > 1) return invalid_argument("codec chain: each filter may appear once");
  const std::uint32_t bits = chain.quantize_bits();
  if (quantizers == 1 && bits != 8 && bits != 16) {
    return invalid_argument("quantize: the code width must be 8 or 16 bits, got " + std::to_string(bits));
  }
  if (chain.lossy()) {
    if (!voxel_type_is_float(type)) {
      return invalid_argument(detail::lossy_part_name(chain) +
                              " is lossy and for float32/float64 data only; this volume is " + voxel_type_name(type) +
                              ": use a lossless codec (lz4, zstd, ...) instead");
    }
    if (chain.codec.id == CodecId::kZfp && bits != 0) {
      return invalid_argument(
          "quantize and zfp do not combine: quantisation is followed by a lossless codec (e.g. zstd)");
    }
  }
  CodecChain out = make_codec_chain(chain.codec, chain.shuffle(), bits);
  BRICKFMT_ASSIGN_OR_RETURN(out.codec.level, detail::resolve_codec_level(chain.codec));
  if (out.codec.id != CodecId::kZfp) out.codec.accuracy = 0;
  return out;
}

}  // namespace brickfmt

namespace brickfmt::detail {

std::string lossy_part_name(const CodecChain& chain) {
  return chain.codec.id == CodecId::kZfp ? "the zfp codec" : "quantize " + std::to_string(chain.quantize_bits());
}

}  // namespace brickfmt::detail
