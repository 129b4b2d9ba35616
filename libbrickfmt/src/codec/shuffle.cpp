// Byte shuffle / unshuffle filter. It runs on every brick in both directions, so the
// common scalar sizes 2, 4 and 8 get SSE2 kernels (baseline on x86-64) that move 16
// elements per step; other sizes, the last < 16 elements and non-x86 builds use the
// scalar loops.
#include <cassert>
#include <cstdint>
#include <cstring>

#include "codec/codec.hpp"

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#define BRICKFMT_SHUFFLE_SSE2 1
#endif

namespace brickfmt::detail {
namespace {

using u8 = std::uint8_t;

// Elements [first, n) of a shuffle with n elements in total.
void shuffle_scalar(const u8* in, u8* out, std::size_t n, std::size_t elem, std::size_t first) {
  for (std::size_t b = 0; b < elem; ++b) {
    u8* plane = out + b * n;
    for (std::size_t i = first; i < n; ++i) plane[i] = in[i * elem + b];
  }
}
void unshuffle_scalar(const u8* in, u8* out, std::size_t n, std::size_t elem, std::size_t first) {
  for (std::size_t b = 0; b < elem; ++b) {
    const u8* plane = in + b * n;
    for (std::size_t i = first; i < n; ++i) out[i * elem + b] = plane[i];
  }
}

#ifdef BRICKFMT_SHUFFLE_SSE2
inline __m128i load(const u8* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)); }
inline void store(u8* p, __m128i v) { _mm_storeu_si128(reinterpret_cast<__m128i*>(p), v); }

// Splits the 32 bytes of (x, y) into their even-indexed and odd-indexed bytes, in order.
// Applied log2(elem) times it separates each byte position of an element.
inline void split(__m128i x, __m128i y, __m128i& even, __m128i& odd) {
  const __m128i low = _mm_set1_epi16(0x00FF);
  even = _mm_packus_epi16(_mm_and_si128(x, low), _mm_and_si128(y, low));
  odd = _mm_packus_epi16(_mm_srli_epi16(x, 8), _mm_srli_epi16(y, 8));
}

// Each kernel handles 16 elements per step and returns how many elements it did.
std::size_t shuffle2_sse2(const u8* in, u8* out, std::size_t n) {
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    __m128i b0, b1;
    split(load(in + 2 * i), load(in + 2 * i + 16), b0, b1);
    store(out + i, b0);
    store(out + n + i, b1);
  }
  return i;
}
std::size_t shuffle4_sse2(const u8* in, u8* out, std::size_t n) {
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    const u8* p = in + 4 * i;
    __m128i e0, o0, e1, o1, b0, b1, b2, b3;
    split(load(p), load(p + 16), e0, o0);  // e: bytes {0,2}, o: bytes {1,3}
    split(load(p + 32), load(p + 48), e1, o1);
    split(e0, e1, b0, b2);
    split(o0, o1, b1, b3);
    store(out + i, b0);
    store(out + n + i, b1);
    store(out + 2 * n + i, b2);
    store(out + 3 * n + i, b3);
  }
  return i;
}
std::size_t shuffle8_sse2(const u8* in, u8* out, std::size_t n) {
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    const u8* p = in + 8 * i;
    __m128i e[4], o[4];  // e: bytes {0,2,4,6}, o: bytes {1,3,5,7}
    for (int k = 0; k < 4; ++k) split(load(p + 32 * k), load(p + 32 * k + 16), e[k], o[k]);
    __m128i ee0, eo0, ee1, eo1, oe0, oo0, oe1, oo1;
    split(e[0], e[1], ee0, eo0);  // ee: {0,4}, eo: {2,6}
    split(e[2], e[3], ee1, eo1);
    split(o[0], o[1], oe0, oo0);  // oe: {1,5}, oo: {3,7}
    split(o[2], o[3], oe1, oo1);
    __m128i b[8];
    split(ee0, ee1, b[0], b[4]);
    split(eo0, eo1, b[2], b[6]);
    split(oe0, oe1, b[1], b[5]);
    split(oo0, oo1, b[3], b[7]);
    for (int k = 0; k < 8; ++k) store(out + k * n + i, b[k]);
  }
  return i;
}

std::size_t unshuffle2_sse2(const u8* in, u8* out, std::size_t n) {
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    const __m128i b0 = load(in + i), b1 = load(in + n + i);
    store(out + 2 * i, _mm_unpacklo_epi8(b0, b1));
    store(out + 2 * i + 16, _mm_unpackhi_epi8(b0, b1));
  }
  return i;
}
std::size_t unshuffle4_sse2(const u8* in, u8* out, std::size_t n) {
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    const __m128i b0 = load(in + i), b1 = load(in + n + i);
    const __m128i b2 = load(in + 2 * n + i), b3 = load(in + 3 * n + i);
    const __m128i lo01 = _mm_unpacklo_epi8(b0, b1), hi01 = _mm_unpackhi_epi8(b0, b1);
    const __m128i lo23 = _mm_unpacklo_epi8(b2, b3), hi23 = _mm_unpackhi_epi8(b2, b3);
    u8* p = out + 4 * i;
    store(p, _mm_unpacklo_epi16(lo01, lo23));
    store(p + 16, _mm_unpackhi_epi16(lo01, lo23));
    store(p + 32, _mm_unpacklo_epi16(hi01, hi23));
    store(p + 48, _mm_unpackhi_epi16(hi01, hi23));
  }
  return i;
}
std::size_t unshuffle8_sse2(const u8* in, u8* out, std::size_t n) {
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    __m128i b[8];
    for (int k = 0; k < 8; ++k) b[k] = load(in + k * n + i);
    // Pairs of byte planes → 16-bit lanes → 32-bit lanes → whole 8-byte elements.
    __m128i w[8];  // w[2j]: elements 0-7 bytes {2j,2j+1}; w[2j+1]: elements 8-15
    for (int j = 0; j < 4; ++j) {
      w[2 * j] = _mm_unpacklo_epi8(b[2 * j], b[2 * j + 1]);
      w[2 * j + 1] = _mm_unpackhi_epi8(b[2 * j], b[2 * j + 1]);
    }
    __m128i d[8];  // d[0..3]: bytes 0-3 of elements 0-3, 4-7, 8-11, 12-15; d[4..7]: bytes 4-7
    for (int h = 0; h < 2; ++h) {
      d[4 * h + 0] = _mm_unpacklo_epi16(w[4 * h + 0], w[4 * h + 2]);
      d[4 * h + 1] = _mm_unpackhi_epi16(w[4 * h + 0], w[4 * h + 2]);
      d[4 * h + 2] = _mm_unpacklo_epi16(w[4 * h + 1], w[4 * h + 3]);
      d[4 * h + 3] = _mm_unpackhi_epi16(w[4 * h + 1], w[4 * h + 3]);
    }
    u8* p = out + 8 * i;
    for (int q = 0; q < 4; ++q) {  // q-th group of 4 elements
      store(p + 32 * q, _mm_unpacklo_epi32(d[q], d[4 + q]));
      store(p + 32 * q + 16, _mm_unpackhi_epi32(d[q], d[4 + q]));
    }
  }
  return i;
}
#endif  // BRICKFMT_SHUFFLE_SSE2

// Both directions: the same edge cases and tail, a kernel for 2-, 4- and 8-byte elements.
template <bool kShuffle>
void transpose_bytes(std::span<const std::byte> in, std::span<std::byte> out, std::size_t elem_size) {
  assert(in.size() == out.size());
  const auto* src = reinterpret_cast<const u8*>(in.data());
  auto* dst = reinterpret_cast<u8*>(out.data());
  if (elem_size <= 1 || in.size() < elem_size) {
    if (!in.empty()) std::memcpy(dst, src, in.size());
    return;
  }
  const std::size_t n = in.size() / elem_size;
  std::size_t done = 0;
#ifdef BRICKFMT_SHUFFLE_SSE2
  if (elem_size == 2) done = kShuffle ? shuffle2_sse2(src, dst, n) : unshuffle2_sse2(src, dst, n);
  if (elem_size == 4) done = kShuffle ? shuffle4_sse2(src, dst, n) : unshuffle4_sse2(src, dst, n);
  if (elem_size == 8) done = kShuffle ? shuffle8_sse2(src, dst, n) : unshuffle8_sse2(src, dst, n);
#endif
  if (kShuffle) {
    shuffle_scalar(src, dst, n, elem_size, done);
  } else {
    unshuffle_scalar(src, dst, n, elem_size, done);
  }
  const std::size_t body = n * elem_size;
  if (body != in.size()) std::memcpy(dst + body, src + body, in.size() - body);
}

}  // namespace

void shuffle_bytes(std::span<const std::byte> in, std::span<std::byte> out, std::size_t elem_size) {
  transpose_bytes<true>(in, out, elem_size);
}

void unshuffle_bytes(std::span<const std::byte> in, std::span<std::byte> out, std::size_t elem_size) {
  transpose_bytes<false>(in, out, elem_size);
}

}  // namespace brickfmt::detail
