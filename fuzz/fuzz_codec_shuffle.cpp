// The byte shuffle (SSE2 kernels for element sizes 2, 4, 8): equal to spec
// §8.1's definition for every element size and length, and unshuffle inverts it.
// Input: byte 0 = element size (mod 17), then the bytes to shuffle.
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::size_t elem = data[0] % 17;
  const auto* bytes = reinterpret_cast<const std::byte*>(data) + 1;
  const std::span<const std::byte> in(bytes, size - 1);
  std::vector<std::byte> shuffled(in.size()), back(in.size()), expected(in.begin(), in.end());
  brickfmt::detail::shuffle_bytes(in, shuffled, elem);
  if (elem > 1) {  // spec §8.1; sizes 0 and 1 are plain copies
    const std::size_t m = in.size() / elem;
    for (std::size_t b = 0; b < elem; ++b)
      for (std::size_t i = 0; i < m; ++i) expected[b * m + i] = in[i * elem + b];
  }
  if (shuffled != expected)
    brickfmt_fuzz::fail("shuffle differs from spec 8.1 for element size " + std::to_string(elem));
  brickfmt::detail::unshuffle_bytes(shuffled, back, elem);
  if (!std::equal(back.begin(), back.end(), in.begin())) brickfmt_fuzz::fail("unshuffle does not invert shuffle");
  return 0;
}
