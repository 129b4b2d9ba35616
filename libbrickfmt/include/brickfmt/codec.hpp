// How brick payloads are coded, as plain values: a codec with its level, and the
// codec chain — filters, in order, then one codec — that the builder applies to every
// brick. Describe a chain, resolve it for a voxel type (defaults filled in, every
// parameter checked once), then build with it.
//   auto spec = brickfmt::parse_codec_spec("zstd:3");              // Result<CodecSpec>
//   brickfmt::CodecChain chain;                                    // shuffle:auto, then lz4
//   chain.codec = *spec;
//   chain.filters = {brickfmt::QuantizeFilter{8}, brickfmt::ShuffleFilter{}};  // lossy, float data only
//   auto resolved = brickfmt::resolve_codec_chain(chain, brickfmt::VoxelType::kF32);
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "brickfmt/export.hpp"
#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"

namespace brickfmt {

// Pinned numeric IDs, written into every brick record: never reorder or reuse.
// kZfp (format 1.2) is lossy: zfp's fixed-accuracy mode, float32/float64 only.
enum class CodecId : std::uint8_t { kNone = 0, kLz4 = 1, kLz4hc = 2, kZstd = 3, kBzip2 = 4, kZfp = 5 };

// Filter bits in a brick record: the filters that brick really went through before its
// codec (reverse order on decode). The file format's record of a CodecChain, per brick.
enum FilterBits : std::uint8_t {
  kFilterShuffle = 1u << 0,     // byte shuffle by scalar size (the code size after quantisation)
  kFilterQuantize8 = 1u << 1,   // format 1.2, lossy: float voxels as 8-bit codes with a per-brick scale/offset
  kFilterQuantize16 = 1u << 2,  // format 1.2, lossy: the same with 16-bit codes
  // bits 3..7 reserved: a reader rejects a record that sets them
};

struct CodecSpec {
  CodecId id = CodecId::kLz4;
  int level = 0;  // 0 = the codec's default; ranges: lz4hc 1..12, zstd 1..22 (and -7..-1), bzip2 1..9
  // zfp only: the absolute error tolerance (finite, > 0); every decoded voxel is within it.
  double accuracy = 0;
  bool operator==(const CodecSpec&) const = default;
};

// "none", "lz4", "lz4hc", "lz4hc:9", "zstd", "zstd:19", "bzip2:9", "zfp:accuracy=1e-3".
BRICKFMT_API Result<CodecSpec> parse_codec_spec(std::string_view text);
BRICKFMT_API std::string to_string(const CodecSpec& spec);
BRICKFMT_API const char* codec_name(CodecId id);
BRICKFMT_API bool codec_id_from_u8(std::uint8_t id, CodecId* out);
// The level that `level == 0` means for this codec.
BRICKFMT_API int default_codec_level(CodecId id);
// True for codecs whose decoded bytes differ from the input (zfp).
BRICKFMT_API bool codec_is_lossy(CodecId id);

// How the byte-shuffle filter is applied to a brick.
enum class ShuffleMode : std::uint8_t {
  kAuto,  // per brick: shuffled when a sample from its middle compresses smaller that way
  kOn,
  kOff,
};
// "auto", "on", "off", and back (exact, lower case; nullopt for anything else).
BRICKFMT_API const char* shuffle_mode_name(ShuffleMode mode);
BRICKFMT_API std::optional<ShuffleMode> parse_shuffle_mode(std::string_view text);

// The filters of a chain. Quantise (format 1.2, lossy, float32/float64 voxels only):
// each brick's values as 8- or 16-bit codes with the brick's own scale and offset, so
// every decoded value is within scale/2 (scale = brick range / 255 or 65535).
struct QuantizeFilter {
  std::uint32_t bits = 16;  // 8 or 16
  bool operator==(const QuantizeFilter&) const = default;
};
// Byte shuffle by scalar size (by the code size after quantisation): bytes of equal
// significance grouped, which makes smooth multi-byte data far more compressible.
struct ShuffleFilter {
  ShuffleMode mode = ShuffleMode::kAuto;
  bool operator==(const ShuffleFilter&) const = default;
};
using CodecFilter = std::variant<QuantizeFilter, ShuffleFilter>;

// A brick's coding as one value: filters, in the order they run, then one codec. The
// default is brick-convert's: shuffle where it helps, then lz4. Each brick records what it
// really went through (BrickRecord::codec, ::filters): a brick that coding does not
// shrink is stored raw (codec none), and one a lossy chain cannot hold (NaN/±Inf, a missed
// zfp tolerance) is stored exactly — with the chain's lossless part, or lz4 after zfp.
// zfp codes voxels itself: the chain's filters then apply only to the bricks stored exactly.
struct CodecChain {
  std::vector<CodecFilter> filters{ShuffleFilter{}};
  CodecSpec codec{CodecId::kLz4, 0};

  // The chain's parameters: the first filter of each kind, 0 or kOff when there is none.
  std::uint32_t quantize_bits() const {
    for (const CodecFilter& f : filters)
      if (const auto* q = std::get_if<QuantizeFilter>(&f)) return q->bits;
    return 0;
  }
  ShuffleMode shuffle() const {
    for (const CodecFilter& f : filters)
      if (const auto* s = std::get_if<ShuffleFilter>(&f)) return s->mode;
    return ShuffleMode::kOff;
  }
  bool lossy() const { return quantize_bits() != 0 || codec_is_lossy(codec.id); }
  bool operator==(const CodecChain&) const = default;
};

// The chain of brick-convert's --codec, --shuffle and --quantize (0 = no quantisation).
BRICKFMT_API CodecChain make_codec_chain(const CodecSpec& codec, ShuffleMode shuffle = ShuffleMode::kAuto,
                                         std::uint32_t quantize_bits = 0);

// The chain for voxels of `type`, complete and checked: the codec's level filled in (0 →
// its default), the filters in the one order the format records — quantise, then shuffle —
// with the shuffle filter always present (kOff when the chain has none). Resolving a
// resolved chain returns it unchanged.
// Errors (kInvalidArgument, the message says which parameter): a level outside the codec's
// range or an unknown codec id; a zfp accuracy that is not finite and > 0; quantisation to
// other than 8 or 16 bits; a filter given twice, or shuffle before quantise; quantise with
// zfp; a lossy chain (zfp, quantise) for integer voxels.
BRICKFMT_API Result<CodecChain> resolve_codec_chain(const CodecChain& chain, VoxelType type);

}  // namespace brickfmt
