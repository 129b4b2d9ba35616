// Quantised bricks (format 1.2): a lossless codec (header byte 6, mod 5), the
// optional shuffle by the code width, then dequantisation (offset/scale checks).
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 8) return 0;
  std::vector<std::uint8_t> input(data, data + size);
  // Always one quantisation width: bit 1 of byte 5 picks 16 bits, else 8.
  const std::uint8_t width =
      (input[5] & brickfmt::kFilterQuantize16) ? brickfmt::kFilterQuantize16 : brickfmt::kFilterQuantize8;
  input[5] = static_cast<std::uint8_t>((input[5] & brickfmt::kFilterShuffle) | width);
  const auto codec = static_cast<brickfmt::CodecId>(input[6] % 5);
  return brickfmt_fuzz::fuzz_decode_brick(input.data(), input.size(), codec, 0xff, true);
}
