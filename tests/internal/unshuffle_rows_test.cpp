// detail::unshuffle_rows: any rows of runs of elements of a shuffled buffer equal the
// same rows of unshuffle_bytes' result, for every scalar size (SSE2 and scalar paths).
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "codec/codec.hpp"

namespace brickfmt::detail {
namespace {

TEST(UnshuffleRows, EveryRunEqualsTheWholeUnshuffle) {
  std::mt19937 rng(5);
  for (std::size_t elem : {1, 2, 3, 4, 8, 16}) {
    for (std::size_t n : {1, 15, 16, 17, 100, 1000}) {
      std::vector<std::byte> raw(n * elem), shuffled(n * elem), whole(n * elem);
      for (auto& b : raw) b = std::byte(rng() & 0xff);
      shuffle_bytes(raw, shuffled, elem);
      unshuffle_bytes(shuffled, whole, elem);
      ASSERT_EQ(whole, raw);
      for (int t = 0; t < 50; ++t) {
        const std::size_t first = rng() % n;
        const std::size_t count = rng() % (n - first + 1);
        const std::size_t stride = count + rng() % 5;
        const std::size_t rows = count == 0 ? 1 : 1 + (n - first - count) / std::max<std::size_t>(stride, 1);
        const std::size_t out_stride = count * elem + 3;  // a gap after each row, which must stay untouched
        std::vector<std::byte> out(rows * out_stride, std::byte{0x77});
        unshuffle_rows(shuffled.data(), n, elem, first, count, rows, stride, out.data(), out_stride);
        for (std::size_t r = 0; r < rows; ++r) {
          const auto row = out.begin() + static_cast<std::ptrdiff_t>(r * out_stride);
          ASSERT_TRUE(std::equal(row, row + static_cast<std::ptrdiff_t>(count * elem),
                                 raw.begin() + static_cast<std::ptrdiff_t>((first + r * stride) * elem)))
              << "elem " << elem << " n " << n << " first " << first << " count " << count << " row " << r;
          for (std::size_t g = count * elem; g < out_stride; ++g) ASSERT_EQ(row[g], std::byte{0x77}) << "wrote past";
        }
      }
    }
  }
}

}  // namespace
}  // namespace brickfmt::detail
