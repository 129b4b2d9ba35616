// Throughput of the brick payload pipeline, through the public API a writer or a renderer
// uses (brickfmt/payload.hpp), on one 64^3 uint16 brick (512 KiB) of CT-like synthetic data:
// encode and decode with each codec, without and with the shuffle filter (the shuffle's own
// cost is the difference of the two rows), the checksum, and memcpy as the ceiling; and the
// lossy chains of format 1.2 (zfp at a few tolerances, 8/16-bit quantisation + zstd:1) on the
// same brick as float32 (2 MiB), with the ratio and the largest error they give.
// BENCHMARK_MAIN lives elsewhere.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "brickfmt/codec.hpp"
#include "brickfmt/payload.hpp"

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

const brickfmt::PayloadShape kU16Brick{brickfmt::VoxelType::kU16, 1, {kEdge, kEdge, kEdge}};

brickfmt::CodecChain chain_of(CodecSpec spec, bool shuffled) {
  return brickfmt::make_codec_chain(spec, shuffled ? brickfmt::ShuffleMode::kOn : brickfmt::ShuffleMode::kOff);
}

void BM_Encode(benchmark::State& state, CodecSpec spec, bool shuffled) {
  const Bytes& raw = ct_brick();
  const brickfmt::CodecChain chain = chain_of(spec, shuffled);
  std::size_t size = 0;
  for (auto _ : state) {
    auto e = brickfmt::encode_payload(chain, kU16Brick, raw);
    if (!e) {
      state.SkipWithError(e.status().message().c_str());
      return;
    }
    size = e->bytes.size();
    benchmark::DoNotOptimize(e->bytes.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * raw.size()));
  state.counters["ratio"] = size ? static_cast<double>(raw.size()) / size : 0.0;
}

void BM_Decode(benchmark::State& state, CodecSpec spec, bool shuffled) {
  const Bytes& raw = ct_brick();
  auto e = brickfmt::encode_payload(chain_of(spec, shuffled), kU16Brick, raw);
  if (!e) {
    state.SkipWithError(e.status().message().c_str());
    return;
  }
  Bytes out(raw.size());
  for (auto _ : state) {
    if (!brickfmt::decode_payload(kU16Brick, e->codec, e->filters, e->bytes, out)) state.SkipWithError("decode failed");
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * raw.size()));
}

#define BRICKFMT_CODEC_BENCH(name, id, level)                                \
  BENCHMARK_CAPTURE(BM_Encode, name, CodecSpec{id, level}, false);           \
  BENCHMARK_CAPTURE(BM_Encode, name##_shuffled, CodecSpec{id, level}, true); \
  BENCHMARK_CAPTURE(BM_Decode, name, CodecSpec{id, level}, false);           \
  BENCHMARK_CAPTURE(BM_Decode, name##_shuffled, CodecSpec{id, level}, true)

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
const brickfmt::PayloadShape kF32Brick{brickfmt::VoxelType::kF32, 1, {kEdge, kEdge, kEdge}};

// The lossy chains: zfp (tolerance > 0), or quantise to `bits` + shuffle + zstd:1.
brickfmt::CodecChain lossy_chain(double tolerance, unsigned bits) {
  if (tolerance > 0) return brickfmt::make_codec_chain(CodecSpec{CodecId::kZfp, 0, tolerance});
  return brickfmt::make_codec_chain(CodecSpec{CodecId::kZstd, 1}, brickfmt::ShuffleMode::kOn, bits);
}

void BM_LossyEncode(benchmark::State& state, double tolerance, unsigned bits) {
  const brickfmt::CodecChain chain = lossy_chain(tolerance, bits);
  std::size_t size = 0;
  for (auto _ : state) {
    auto e = brickfmt::encode_payload(chain, kF32Brick, ct_brick_f32());
    if (!e) {
      state.SkipWithError(e.status().message().c_str());
      return;
    }
    size = e->bytes.size();
    benchmark::DoNotOptimize(e->bytes.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * ct_brick_f32().size()));
  state.counters["ratio"] = size ? static_cast<double>(ct_brick_f32().size()) / size : 0.0;
}

void BM_LossyDecode(benchmark::State& state, double tolerance, unsigned bits) {
  auto e = brickfmt::encode_payload(lossy_chain(tolerance, bits), kF32Brick, ct_brick_f32());
  if (!e) {
    state.SkipWithError(e.status().message().c_str());
    return;
  }
  Bytes out(ct_brick_f32().size());
  for (auto _ : state) {
    if (!brickfmt::decode_payload(kF32Brick, e->codec, e->filters, e->bytes, out)) state.SkipWithError("decode failed");
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * out.size()));
  state.counters["max_err"] = e->max_abs_error;
}

#define BRICKFMT_LOSSY_BENCH(name, tolerance, bits)         \
  BENCHMARK_CAPTURE(BM_LossyEncode, name, tolerance, bits); \
  BENCHMARK_CAPTURE(BM_LossyDecode, name, tolerance, bits)

BRICKFMT_LOSSY_BENCH(zfp_tol_1, 1.0, 0u);  // the brick's noise has sigma 12
BRICKFMT_LOSSY_BENCH(zfp_tol_0_01, 0.01, 0u);
BRICKFMT_LOSSY_BENCH(zfp_tol_1e_4, 1e-4, 0u);
BRICKFMT_LOSSY_BENCH(quantize8_zstd_1, 0.0, 8u);
BRICKFMT_LOSSY_BENCH(quantize16_zstd_1, 0.0, 16u);

void BM_Checksum64(benchmark::State& state) {
  const Bytes& raw = ct_brick();
  for (auto _ : state) benchmark::DoNotOptimize(brickfmt::payload_checksum(raw));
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
