// lz4hc bricks: the same block decoder, seeded with blocks of the HC compressor.
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return brickfmt_fuzz::fuzz_decode_brick(data, size, brickfmt::CodecId::kLz4hc, brickfmt::kFilterShuffle, false);
}
