// bzip2 bricks: one stream, no trailing bytes, exact length; then unshuffle.
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return brickfmt_fuzz::fuzz_decode_brick(data, size, brickfmt::CodecId::kBzip2, brickfmt::kFilterShuffle, false);
}
