// Throughput of the brick payload pipeline pieces on one 64^3 uint16 brick (512 KiB) of
// CT-like synthetic data: each codec (raw and after the shuffle filter), the shuffle
// filter itself, the checksum, and memcpy as the ceiling; and the lossy transforms of format
// 1.2 (zfp at a few tolerances, 8/16-bit quantisation + zstd:1) on the same brick as float32
// (2 MiB), with the ratio and the largest error they give. BENCHMARK_MAIN lives elsewhere.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "brickfmt/codec.hpp"
#include "codec/checksum.hpp"
#include "codec/codec.hpp"
#include "codec/lossy.hpp"
#include "codec/payload.hpp"

namespace {

using brickfmt::CodecId;
using brickfmt::CodecSpec;
using Bytes = std::vector<std::byte>;

constexpr int kEdge = 64;

// Air around a body with two tissue densities, a smooth bias field and scanner noise:
// the mix of flat regions, edges and low-order noise that real CT bricks have.
const Bytes& ct_brick() {
  static const Bytes brick = [] {
    Bytes b(std::size_t{kEdge} * kEdge * kEdge * 2);
    std::mt19937 rng(42);
    std::normal_distribution<float> noise(0.0f, 12.0f);
    std::size_t i = 0;
    for (int z = 0; z < kEdge; ++z) {
      for (int y = 0; y < kEdge; ++y) {
        for (int x = 0; x < kEdge; ++x, ++i) {
          const float dx = x - 32.0f, dy = y - 30.0f, dz = z - 34.0f;
          const float r = std::sqrt(dx * dx + dy * dy + dz * dz);
          float v = r < 28.0f ? 1040.0f : 24.0f;                             // soft tissue vs air
          if (std::sqrt((dx - 8) * (dx - 8) + dy * dy) < 6.0f) v = 1900.0f;  // a bone
          v += 40.0f * std::sin(x * 0.11f) * std::cos(z * 0.07f) + noise(rng);
          const auto u = static_cast<std::uint16_t>(std::clamp(v, 0.0f, 65535.0f));
          std::memcpy(b.data() + 2 * i, &u, 2);
        }
      }
    }
    return b;
  }();
  return brick;
}

const Bytes& input(bool shuffled) {
  static const Bytes filtered = [] {
    Bytes out(ct_brick().size());
    brickfmt::detail::shuffle_bytes(ct_brick(), out, 2);
    return out;
  }();
  return shuffled ? filtered : ct_brick();
}

void BM_CodecCompress(benchmark::State& state, CodecSpec spec, bool shuffled) {
  const Bytes& raw = input(shuffled);
  Bytes packed(brickfmt::detail::compress_bound(spec, raw.size()));
  std::size_t size = 0;
  for (auto _ : state) {
    auto n = brickfmt::detail::compress(spec, raw, packed);
    if (!n) state.SkipWithError(n.status().message().c_str());
    size = n ? *n : 0;
    benchmark::DoNotOptimize(packed.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * raw.size()));
  state.counters["ratio"] = size ? static_cast<double>(raw.size()) / size : 0.0;
}

void BM_CodecDecompress(benchmark::State& state, CodecSpec spec, bool shuffled) {
  const Bytes& raw = input(shuffled);
  Bytes packed(brickfmt::detail::compress_bound(spec, raw.size()));
  auto n = brickfmt::detail::compress(spec, raw, packed);
  if (!n) {
    state.SkipWithError(n.status().message().c_str());
    return;
  }
  packed.resize(*n);
  Bytes out(raw.size());
  for (auto _ : state) {
    if (!brickfmt::detail::decompress(spec.id, packed, out)) state.SkipWithError("decode failed");
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * raw.size()));
}

#define BRICKFMT_CODEC_BENCH(name, id, level)                                       \
  BENCHMARK_CAPTURE(BM_CodecCompress, name, CodecSpec{id, level}, false);           \
  BENCHMARK_CAPTURE(BM_CodecCompress, name##_shuffled, CodecSpec{id, level}, true); \
  BENCHMARK_CAPTURE(BM_CodecDecompress, name, CodecSpec{id, level}, false);         \
  BENCHMARK_CAPTURE(BM_CodecDecompress, name##_shuffled, CodecSpec{id, level}, true)

BRICKFMT_CODEC_BENCH(none, CodecId::kNone, 0);
BRICKFMT_CODEC_BENCH(lz4, CodecId::kLz4, 0);
BRICKFMT_CODEC_BENCH(lz4hc_9, CodecId::kLz4hc, 9);  // lz4hc's default
BRICKFMT_CODEC_BENCH(zstd_1, CodecId::kZstd, 1);
BRICKFMT_CODEC_BENCH(zstd_3, CodecId::kZstd, 3);    // zstd's default
BRICKFMT_CODEC_BENCH(bzip2_9, CodecId::kBzip2, 9);  // bzip2's default

// ---- lossy (format 1.2): the CT brick as float32, so the values and noise are the same.
const Bytes& ct_brick_f32() {
  static const Bytes brick = [] {
    const Bytes& u = ct_brick();
    Bytes b(u.size() * 2);
    for (std::size_t i = 0; i < u.size() / 2; ++i) {
      std::uint16_t v;
      std::memcpy(&v, u.data() + 2 * i, 2);
      const float f = static_cast<float>(v);
      std::memcpy(b.data() + 4 * i, &f, 4);
    }
    return b;
  }();
  return brick;
}
const brickfmt::detail::BrickShape kF32Brick{brickfmt::VoxelType::kF32, 1, {kEdge, kEdge, kEdge}};

// Stored bytes as the writer makes them: zfp (tolerance > 0) or quantise + zstd:1 (bits).
Bytes encode_lossy(double tolerance, unsigned bits, std::uint8_t* filters, brickfmt::Status* status) {
  const Bytes& raw = ct_brick_f32();
  Bytes out;
  if (tolerance > 0) {
    *filters = 0;
    *status = brickfmt::detail::zfp_encode(kF32Brick, tolerance, raw, &out);
    return out;
  }
  Bytes q(brickfmt::detail::quantized_bytes(kF32Brick, bits));
  brickfmt::detail::quantize(kF32Brick, bits, raw, q);
  Bytes shuffled(q.size());
  brickfmt::detail::shuffle_bytes(q, shuffled, bits / 8);
  const CodecSpec zstd{CodecId::kZstd, 1};
  out.resize(brickfmt::detail::compress_bound(zstd, q.size()));
  auto n = brickfmt::detail::compress(zstd, bits == 16 ? shuffled : q, out);
  if (!n) *status = n.status();
  out.resize(n ? *n : 0);
  *filters = static_cast<std::uint8_t>((bits == 8 ? brickfmt::kFilterQuantize8 : brickfmt::kFilterQuantize16) |
                                       (bits == 16 ? brickfmt::kFilterShuffle : 0));
  return out;
}

void BM_LossyEncode(benchmark::State& state, double tolerance, unsigned bits) {
  std::uint8_t filters = 0;
  brickfmt::Status status;
  Bytes out;
  for (auto _ : state) {
    out = encode_lossy(tolerance, bits, &filters, &status);
    benchmark::DoNotOptimize(out.data());
  }
  if (!status) state.SkipWithError(status.message().c_str());
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * ct_brick_f32().size()));
  state.counters["ratio"] = out.empty() ? 0.0 : static_cast<double>(ct_brick_f32().size()) / out.size();
}

void BM_LossyDecode(benchmark::State& state, double tolerance, unsigned bits) {
  std::uint8_t filters = 0;
  brickfmt::Status status;
  const Bytes stored = encode_lossy(tolerance, bits, &filters, &status);
  const CodecId codec = tolerance > 0 ? CodecId::kZfp : CodecId::kZstd;
  Bytes out(ct_brick_f32().size());
  for (auto _ : state) {
    if (!brickfmt::detail::decode_payload(kF32Brick, codec, filters, stored, out)) state.SkipWithError("decode failed");
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * out.size()));
  state.counters["max_err"] = brickfmt::detail::measure_error(kF32Brick.type, ct_brick_f32(), out);
}

#define BRICKFMT_LOSSY_BENCH(name, tolerance, bits)         \
  BENCHMARK_CAPTURE(BM_LossyEncode, name, tolerance, bits); \
  BENCHMARK_CAPTURE(BM_LossyDecode, name, tolerance, bits)

BRICKFMT_LOSSY_BENCH(zfp_tol_1, 1.0, 0u);  // the brick's noise has sigma 12
BRICKFMT_LOSSY_BENCH(zfp_tol_0_01, 0.01, 0u);
BRICKFMT_LOSSY_BENCH(zfp_tol_1e_4, 1e-4, 0u);
BRICKFMT_LOSSY_BENCH(quantize8_zstd_1, 0.0, 8u);
BRICKFMT_LOSSY_BENCH(quantize16_zstd_1, 0.0, 16u);

void BM_Shuffle(benchmark::State& state) {
  const Bytes& raw = ct_brick();
  Bytes out(raw.size());
  const auto elem = static_cast<std::size_t>(state.range(0));
  for (auto _ : state) {
    brickfmt::detail::shuffle_bytes(raw, out, elem);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * raw.size()));
}
BENCHMARK(BM_Shuffle)->Arg(2)->Arg(4)->Arg(8);

void BM_Unshuffle(benchmark::State& state) {
  const Bytes& raw = ct_brick();
  Bytes out(raw.size());
  const auto elem = static_cast<std::size_t>(state.range(0));
  for (auto _ : state) {
    brickfmt::detail::unshuffle_bytes(raw, out, elem);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * raw.size()));
}
BENCHMARK(BM_Unshuffle)->Arg(2)->Arg(4)->Arg(8);

void BM_Checksum64(benchmark::State& state) {
  const Bytes& raw = ct_brick();
  for (auto _ : state) benchmark::DoNotOptimize(brickfmt::detail::checksum64(raw));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * raw.size()));
}
BENCHMARK(BM_Checksum64);

void BM_Memcpy(benchmark::State& state) {  // the ceiling every byte-moving pass is held to
  const Bytes& raw = ct_brick();
  Bytes out(raw.size());
  for (auto _ : state) {
    std::memcpy(out.data(), raw.data(), raw.size());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * raw.size()));
}
BENCHMARK(BM_Memcpy);

}  // namespace
