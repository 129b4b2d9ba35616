// zfp bricks (format 1.2): stream length table, headers (type, extent, mode), bounded decoding.
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return brickfmt_fuzz::fuzz_decode_brick(data, size, brickfmt::CodecId::kZfp, 0, true);
}
