// Codec and filter choices for brick payloads, as plain values.
//   auto spec = brickfmt::parse_codec_spec("zstd:3");              // Result<CodecSpec>
//   auto lossy = brickfmt::parse_codec_spec("zfp:accuracy=1e-3");  // lossy, float data only
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "brickfmt/status.hpp"

namespace brickfmt {

// Pinned numeric IDs, written into every brick record: never reorder or reuse.
// kZfp (format 1.2) is lossy: zfp's fixed-accuracy mode, float32/float64 only.
enum class CodecId : std::uint8_t { kNone = 0, kLz4 = 1, kLz4hc = 2, kZstd = 3, kBzip2 = 4, kZfp = 5 };

// Filter bits in a brick record, applied before the codec (reverse order on decode).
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
};

// "none", "lz4", "lz4hc", "lz4hc:9", "zstd", "zstd:19", "bzip2:9", "zfp:accuracy=1e-3".
Result<CodecSpec> parse_codec_spec(std::string_view text);
std::string to_string(const CodecSpec& spec);
const char* codec_name(CodecId id);
bool codec_id_from_u8(std::uint8_t id, CodecId* out);
// The level that `level == 0` means for this codec.
int default_codec_level(CodecId id);
// True for codecs whose decoded bytes differ from the input (zfp).
bool codec_is_lossy(CodecId id);

}  // namespace brickfmt
