// zstd bricks: exactly one frame, declared content size, exact length; then unshuffle.
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return brickfmt_fuzz::fuzz_decode_brick(data, size, brickfmt::CodecId::kZstd, brickfmt::kFilterShuffle, false);
}
