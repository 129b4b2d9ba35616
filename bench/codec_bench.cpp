// Throughput of the brick payload pipeline pieces on one 64^3 uint16 brick (512 KiB) of
// CT-like synthetic data: each codec (raw and after the shuffle filter), the shuffle
// filter itself, the checksum, and memcpy as the ceiling. BENCHMARK_MAIN lives elsewhere.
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
