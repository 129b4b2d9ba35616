// lz4 block decoding (LZ4_decompress_safe, exact length) and the unshuffle after it.
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return brickfmt_fuzz::fuzz_decode_brick(data, size, brickfmt::CodecId::kLz4, brickfmt::kFilterShuffle, false);
}
