// Format 1.2's opt-in lossy coding: zfp in fixed-accuracy mode and 8/16-bit quantisation.
// Every decoded voxel within the bound the file records (and, for zfp, within the
// tolerance asked for), min/max conservative for the decoded values, NaN/±Inf bricks
// exact, integer input refused, options parsed, odd sizes, thread-count independence,
// and untrusted zfp/quantised payloads rejected cleanly.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "codec/lossy.hpp"
#include "codec/payload.hpp"
#include "memory_source.hpp"

namespace brickfmt {
namespace {

using testing::MemorySource;
using testing::TempDir;

template <class T>
VolumeDesc desc_of(const Vec3u& dims, std::uint32_t comps = 1) {
  VolumeDesc d;
  d.dims = dims;
  d.type = sizeof(T) == 4 ? VoxelType::kF32 : VoxelType::kF64;
  d.components = comps;
  return d;
}

template <class T>
std::vector<std::byte> bytes_of(const std::vector<T>& v) {
  std::vector<std::byte> b(v.size() * sizeof(T));
  std::memcpy(b.data(), v.data(), b.size());
  return b;
}

std::string read_whole_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

Result<Reader> build(const VolumeDesc& d, const std::vector<std::byte>& data, BuildOptions opt,
                     const std::string& path) {
  MemorySource src(d, data);
  if (opt.threads == 0) opt.threads = 2;
  auto r = build_file(src, opt, path);
  if (!r) return r.status();
  return Reader::open(path);
}

// Checks every level-0 voxel against the input within `bound`, and every brick's
// min/max against its decoded stored box. Returns the largest error seen.
template <class T>
double check_file(const Reader& r, const std::vector<T>& input, double bound) {
  const auto& d = r.description();
  const std::uint32_t C = d.volume.components;
  std::vector<T> level0(input.size());
  EXPECT_TRUE(r.read_box(0, Box{{0, 0, 0}, d.volume.dims},
                         std::span(reinterpret_cast<std::byte*>(level0.data()), level0.size() * sizeof(T))));
  double worst = 0;
  for (std::size_t i = 0; i < input.size(); ++i) {
    if (std::isnan(input[i])) {
      EXPECT_TRUE(std::isnan(level0[i])) << i;
      continue;
    }
    if (std::isinf(input[i])) {
      EXPECT_EQ(level0[i], input[i]) << i;
      continue;
    }
    const double e = std::fabs(static_cast<double>(level0[i]) - static_cast<double>(input[i]));
    EXPECT_LE(e, bound) << "voxel " << i << ": " << input[i] << " -> " << level0[i];
    worst = std::max(worst, e);
  }
  for (std::size_t k = 0; k < r.level_count(); ++k) {
    const Vec3u g = r.level(k).brick_grid;
    for (std::uint64_t z = 0; z < g[2]; ++z)
      for (std::uint64_t y = 0; y < g[1]; ++y)
        for (std::uint64_t x = 0; x < g[0]; ++x) {
          const Vec3u pos{x, y, z};
          std::vector<T> b(r.brick_bytes(k, pos, true) / sizeof(T));
          EXPECT_TRUE(
              r.read_brick(k, pos, std::span(reinterpret_cast<std::byte*>(b.data()), b.size() * sizeof(T)), true));
          const BrickRecord& rec = r.brick(k, pos);
          for (std::size_t i = 0; i < b.size(); ++i) {
            if (std::isnan(b[i])) continue;
            const std::uint32_t c = static_cast<std::uint32_t>(i % C);
            EXPECT_GE(b[i], rec.min[c].as<T>()) << "min is not conservative, level " << k;
            EXPECT_LE(b[i], rec.max[c].as<T>()) << "max is not conservative, level " << k;
          }
        }
  }
  return worst;
}

template <class T>
std::vector<T> make_field(const Vec3u& dims, const std::string& kind, std::uint32_t comps = 1) {
  std::vector<T> v(product(dims) * comps);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::uint64_t voxel = i / comps, x = voxel % dims[0], y = voxel / dims[0] % dims[1],
                        z = voxel / dims[0] / dims[1];
    double val = 0;
    if (kind == "random") val = u(rng) * 100;
    if (kind == "smooth") val = std::sin(0.1 * double(x)) + std::cos(0.07 * double(y)) * double(z) * 0.1;
    if (kind == "constant") val = 3.25;
    if (kind == "denormal") val = (u(rng) + 1) * (sizeof(T) == 4 ? 1e-40 : 1e-310);
    if (kind == "huge") val = u(rng) * (sizeof(T) == 4 ? 3e38 : 1e307);
    if (kind == "mixed") val = (x % 5 == 0) ? 1e30 : u(rng);  // one block holds 1e30 and ~1
    v[i] = static_cast<T>(val + static_cast<double>(i % comps));
  }
  return v;
}

template <class T>
void zfp_case(const std::string& kind, double tol) {
  SCOPED_TRACE(kind + " tol " + std::to_string(tol) + (sizeof(T) == 4 ? " f32" : " f64"));
  const Vec3u dims{23, 19, 17};
  const auto input = make_field<T>(dims, kind);
  TempDir dir;
  BuildOptions opt;
  opt.brick_inner = {8, 8, 8};
  opt.chain.codec = CodecSpec{CodecId::kZfp, 0, tol};
  auto r = build(desc_of<T>(dims), bytes_of(input), opt, dir.file("z.brick"));
  ASSERT_TRUE(r) << r.status().message();
  ASSERT_TRUE(r->description().lossy);
  const LossyInfo& l = *r->description().lossy;
  EXPECT_EQ(l.method, LossyMethod::kZfpAccuracy);
  EXPECT_EQ(l.nominal_bound, tol);
  EXPECT_LE(l.max_abs_error, tol);
  EXPECT_EQ(r->description().codec.id, CodecId::kZfp);
  EXPECT_EQ(r->description().codec.accuracy, tol);
  const double worst = check_file(*r, input, tol);
  EXPECT_LE(worst, l.level_max_abs_error[0]);
}

TEST(LossyZfp, EveryVoxelWithinTheTolerance) {
  for (const char* kind : {"random", "smooth", "constant", "denormal", "huge", "mixed"}) {
    for (double tol : {1e-1, 1e-3, 1e-6}) {
      zfp_case<float>(kind, tol);
      zfp_case<double>(kind, tol);
    }
  }
}

TEST(LossyZfp, CompressesSmoothDataAndFallsBackWhereZfpCannotHold) {
  const Vec3u dims{32, 32, 32};
  TempDir dir;
  BuildOptions opt;
  opt.brick_inner = {16, 16, 16};
  opt.chain.codec = CodecSpec{CodecId::kZfp, 0, 1e-3};
  const auto smooth = make_field<float>(dims, "smooth");
  auto r = build(desc_of<float>(dims), bytes_of(smooth), opt, dir.file("s.brick"));
  ASSERT_TRUE(r);
  for (const BrickRecord& b : r->bricks(0)) EXPECT_EQ(b.codec, CodecId::kZfp);
  std::uint64_t payload = 0;
  for (const BrickRecord& b : r->bricks(0)) payload += b.stored_bytes;
  EXPECT_LT(payload, product(dims) * 4 / 3) << "smooth float data at 1e-3 should shrink well";
  // 1e30 and ~1 in one zfp block: block floating point cannot keep ~1 within 1e-3, so the
  // writer stores those bricks exactly (lz4) — and the file says so.
  const auto mixed = make_field<float>(dims, "mixed");
  auto m = build(desc_of<float>(dims), bytes_of(mixed), opt, dir.file("m.brick"));
  ASSERT_TRUE(m);
  for (const BrickRecord& b : m->bricks(0)) EXPECT_NE(b.codec, CodecId::kZfp);
  EXPECT_EQ(m->description().lossy->level_max_abs_error[0], 0.0);
}

TEST(LossyZfp, MultiComponentFloat64) {
  const Vec3u dims{13, 11, 9};
  const auto input = make_field<double>(dims, "smooth", 3);
  TempDir dir;
  BuildOptions opt;
  opt.brick_inner = {6, 6, 6};
  opt.ghost = 2;
  opt.chain.codec = CodecSpec{CodecId::kZfp, 0, 1e-9};
  auto r = build(desc_of<double>(dims, 3), bytes_of(input), opt, dir.file("c.brick"));
  ASSERT_TRUE(r);
  check_file(*r, input, 1e-9);
}

template <class T>
void quantize_case(unsigned bits, const std::string& kind, CodecSpec codec) {
  SCOPED_TRACE(kind + " q" + std::to_string(bits));
  const Vec3u dims{21, 17, 13};
  const auto input = make_field<T>(dims, kind);
  TempDir dir;
  BuildOptions opt;
  opt.brick_inner = {8, 8, 8};
  opt.chain = make_codec_chain(codec, ShuffleMode::kAuto, bits);
  auto r = build(desc_of<T>(dims), bytes_of(input), opt, dir.file("q.brick"));
  ASSERT_TRUE(r) << r.status().message();
  const LossyInfo& l = *r->description().lossy;
  EXPECT_EQ(l.method, LossyMethod::kQuantize);
  EXPECT_EQ(l.bits, bits);
  // scale/2 per brick; the final rounding to the voxel type may add half an ulp.
  double lo = INFINITY, hi = -INFINITY;
  for (T v : input) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
  const double full_range_half_step = (hi - lo) / (bits == 8 ? 255.0 : 65535.0) / 2;
  EXPECT_LE(l.nominal_bound, full_range_half_step * (1 + 1e-12));
  const double ulp = std::max(std::max(std::fabs(lo), std::fabs(hi)) * std::numeric_limits<T>::epsilon(),
                              double(std::numeric_limits<T>::denorm_min()));
  EXPECT_LE(l.max_abs_error, l.nominal_bound + ulp);
  const double worst = check_file(*r, input, l.max_abs_error);
  EXPECT_LE(worst, l.level_max_abs_error[0]);  // (the recorded bound also covers the ghosts)
  std::uint64_t quantized = 0;
  for (const BrickRecord& b : r->bricks(0)) {
    quantized += (b.filters & (bits == 8 ? kFilterQuantize8 : kFilterQuantize16)) != 0;
  }
  if (kind != "constant") {
    EXPECT_GT(quantized, 0u);
  }
}

TEST(LossyQuantize, WithinTheRecordedBound) {
  for (unsigned bits : {8u, 16u}) {
    for (const char* kind : {"random", "smooth", "constant", "denormal", "huge"}) {
      quantize_case<float>(bits, kind, CodecSpec{CodecId::kZstd, 3});
      quantize_case<double>(bits, kind, CodecSpec{CodecId::kLz4, 0});
    }
    quantize_case<float>(bits, "smooth", CodecSpec{CodecId::kNone, 0});
    quantize_case<double>(bits, "smooth", CodecSpec{CodecId::kBzip2, 9});
  }
}

// §8.7: a brick holding NaN or ±Inf (in its stored box, ghosts included) is stored exactly;
// the others stay lossy.
TEST(LossySpecials, BricksWithNanOrInfAreExact) {
  const Vec3u dims{16, 16, 16};
  for (int method = 0; method < 2; ++method) {
    auto input = make_field<float>(dims, "smooth");
    input[0] = std::numeric_limits<float>::quiet_NaN();
    input[product(dims) - 1] = std::numeric_limits<float>::infinity();
    input[8 * 16 * 16 + 3] = -std::numeric_limits<float>::infinity();
    TempDir dir;
    BuildOptions opt;
    opt.brick_inner = {8, 8, 8};
    if (method == 0)
      opt.chain.codec = CodecSpec{CodecId::kZfp, 0, 1e-4};
    else
      opt.chain = make_codec_chain(opt.chain.codec, opt.chain.shuffle(), 16);
    auto r = build(desc_of<float>(dims), bytes_of(input), opt, dir.file("n.brick"));
    ASSERT_TRUE(r);
    const LossyInfo& l = *r->description().lossy;
    check_file(*r, input, l.max_abs_error);
    std::uint64_t exact = 0, lossy = 0;
    for (const BrickRecord& b : r->bricks(0)) {
      const bool is_lossy = b.codec == CodecId::kZfp || (b.filters & (kFilterQuantize8 | kFilterQuantize16));
      (is_lossy ? lossy : exact) += 1;
    }
    EXPECT_EQ(exact, 3u) << "the three bricks with a special value";
    EXPECT_EQ(lossy, 5u);
    EXPECT_EQ(r->histogram(0, 0).nan_count, 1u);
  }
}

TEST(LossyOptions, IntegerInputAndBadCombinationsAreRefused) {
  VolumeDesc d;
  d.dims = {8, 8, 8};
  d.type = VoxelType::kU16;
  std::vector<std::byte> data(product(d.dims) * 2, std::byte{7});
  data[5] = std::byte{1};
  TempDir dir;
  for (int i = 0; i < 2; ++i) {
    BuildOptions opt;
    if (i == 0)
      opt.chain.codec = CodecSpec{CodecId::kZfp, 0, 1e-3};
    else
      opt.chain = make_codec_chain(opt.chain.codec, opt.chain.shuffle(), 8);
    MemorySource src(d, data);
    auto r = build_file(src, opt, dir.file("i.brick"));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(r.status().message().find("lossless"), std::string::npos) << r.status().message();
    EXPECT_FALSE(std::filesystem::exists(dir.file("i.brick")));
  }
  const auto f = make_field<float>({8, 8, 8}, "smooth");
  const auto fd = desc_of<float>({8, 8, 8});
  BuildOptions both;
  both.chain.codec = CodecSpec{CodecId::kZfp, 0, 1e-3};
  both.chain = make_codec_chain(both.chain.codec, both.chain.shuffle(), 8);
  EXPECT_FALSE(build(fd, bytes_of(f), both, dir.file("b.brick")));
  BuildOptions width;
  width.chain = make_codec_chain(width.chain.codec, width.chain.shuffle(), 12);
  EXPECT_FALSE(build(fd, bytes_of(f), width, dir.file("w.brick")));
  BuildOptions sub;
  sub.chain = make_codec_chain(sub.chain.codec, sub.chain.shuffle(), 8);
  sub.brick_inner = {8, 8, 8};
  sub.sub_brick_stats.emplace().push_back({{4, 4, 4}, 1});
  EXPECT_FALSE(build(fd, bytes_of(f), sub, dir.file("s.brick")));
  BuildOptions zero;
  zero.chain.codec = CodecSpec{CodecId::kZfp, 0, 0.0};
  EXPECT_FALSE(build(fd, bytes_of(f), zero, dir.file("z.brick")));
}

TEST(LossyOptions, ZfpCodecText) {
  auto c = parse_codec_spec("zfp:accuracy=1e-3");
  ASSERT_TRUE(c);
  EXPECT_EQ(c->id, CodecId::kZfp);
  EXPECT_EQ(c->accuracy, 1e-3);
  EXPECT_EQ(to_string(*c), "zfp:accuracy=0.001");
  EXPECT_EQ(parse_codec_spec(to_string(*c))->accuracy, 1e-3);
  EXPECT_EQ(parse_codec_spec("zfp:accuracy=0.25")->accuracy, 0.25);
  EXPECT_TRUE(codec_is_lossy(CodecId::kZfp));
  EXPECT_FALSE(codec_is_lossy(CodecId::kZstd));
  for (const char* bad :
       {"zfp", "zfp:", "zfp:3", "zfp:accuracy=", "zfp:accuracy=0", "zfp:accuracy=-1", "zfp:accuracy=inf",
        "zfp:accuracy=nan", "zfp:accuracy=1e-3x", "zfp:rate=8", "zfp:accuracy=1e999"}) {
    auto r = parse_codec_spec(bad);
    EXPECT_FALSE(r) << bad;
    if (!r) {
      EXPECT_NE(r.status().message().find("zfp:accuracy=TOL"), std::string::npos) << r.status().message();
    }
  }
}

TEST(LossyShapes, OneVoxelAndPrimeSizes) {
  TempDir dir;
  for (const Vec3u dims : {Vec3u{1, 1, 1}, Vec3u{1, 1, 7}, Vec3u{13, 7, 11}, Vec3u{3, 2, 5}}) {
    for (int method = 0; method < 3; ++method) {
      const auto input = make_field<float>(dims, "random");
      BuildOptions opt;
      opt.brick_inner = {5, 3, 7};
      opt.ghost = method == 2 ? 0 : 1;
      if (method == 0) opt.chain.codec = CodecSpec{CodecId::kZfp, 0, 1e-2};
      if (method >= 1) opt.chain = make_codec_chain(opt.chain.codec, opt.chain.shuffle(), method == 1 ? 8 : 16);
      auto r = build(desc_of<float>(dims), bytes_of(input), opt, dir.file("p.brick"));
      ASSERT_TRUE(r) << r.status().message();
      const double bound = r->description().lossy->max_abs_error;
      if (method == 0) {
        EXPECT_LE(bound, 1e-2);
      }
      check_file(*r, input, bound);
    }
  }
}

TEST(LossyBuild, ByteIdenticalForAnyThreadCount) {
  const Vec3u dims{40, 36, 33};
  const auto input = make_field<float>(dims, "smooth");
  TempDir dir;
  for (int method = 0; method < 2; ++method) {
    std::vector<std::string> files;
    for (unsigned threads : {1u, 2u, 5u}) {
      BuildOptions opt;
      opt.brick_inner = {8, 8, 8};
      opt.threads = threads;
      if (method == 0)
        opt.chain.codec = CodecSpec{CodecId::kZfp, 0, 1e-4};
      else
        opt.chain = make_codec_chain(CodecSpec{CodecId::kZstd, 1}, ShuffleMode::kAuto, 8);
      const std::string path = dir.file("t" + std::to_string(threads) + ".brick");
      ASSERT_TRUE(build(desc_of<float>(dims), bytes_of(input), opt, path));
      files.push_back(read_whole_file(path));
    }
    EXPECT_EQ(files[0], files[1]);
    EXPECT_EQ(files[0], files[2]);
  }
}

TEST(LossyPayloads, UntrustedZfpBytesAreRejected) {
  const detail::BrickShape b{VoxelType::kF32, 1, {10, 9, 8}};
  const auto input = make_field<float>(b.dims, "smooth");
  const auto raw = bytes_of(input);
  std::vector<std::byte> stored;
  ASSERT_TRUE(detail::zfp_encode(b, 1e-3, raw, &stored));
  std::vector<std::byte> out(raw.size());
  ASSERT_TRUE(detail::zfp_decode(b, stored, out));
  EXPECT_LE(detail::measure_error(b.type, raw, out), 1e-3);
  // Truncated, extended, wrong shape, wrong type, garbage: corrupt, never a crash.
  auto expect_corrupt = [&](const detail::BrickShape& shape, std::vector<std::byte> bytes, const char* what) {
    std::vector<std::byte> o(shape.raw_bytes());
    const Status s = detail::zfp_decode(shape, bytes, o);
    EXPECT_FALSE(s) << what;
    EXPECT_EQ(s.code(), ErrorCode::kCorrupt) << what << ": " << s.message();
  };
  expect_corrupt(b, std::vector<std::byte>(stored.begin(), stored.end() - 8), "truncated");
  auto longer = stored;
  longer.push_back(std::byte{0});
  expect_corrupt(b, longer, "extended");
  expect_corrupt(detail::BrickShape{VoxelType::kF32, 1, {10, 9, 7}}, stored, "another extent");
  expect_corrupt(detail::BrickShape{VoxelType::kF64, 1, {10, 9, 8}}, stored, "another type");
  expect_corrupt(b, {}, "empty");
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    auto bad = stored;
    // Keep the length table right so the decoder itself sees the damage.
    for (int j = 0; j < 4; ++j) bad[4 + rng() % (bad.size() - 4)] ^= std::byte(1u << (rng() % 8));
    std::vector<std::byte> o(raw.size());
    (void)detail::zfp_decode(b, bad, o);  // may decode to other values; must stay in bounds
  }
  // A declared stream length beyond zfp's maximum for the brick.
  auto huge = stored;
  const std::uint32_t big = 1u << 30;
  std::memcpy(huge.data(), &big, 4);
  expect_corrupt(b, huge, "length beyond the maximum");
}

TEST(LossyPayloads, QuantisedPayloadChecks) {
  const detail::BrickShape b{VoxelType::kF64, 2, {4, 3, 2}};
  std::vector<double> v(b.voxels() * 2);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = double(i) * 0.37 - 3;
  const auto raw = bytes_of(v);
  std::vector<std::byte> q(detail::quantized_bytes(b, 8));
  EXPECT_EQ(q.size(), 32u + 24u * 2u);
  const double half = detail::quantize(b, 8, raw, q);
  EXPECT_GT(half, 0);
  std::vector<std::byte> out(raw.size());
  ASSERT_TRUE(detail::dequantize(b, 8, q, out));
  EXPECT_LE(detail::measure_error(b.type, raw, out), half * (1 + 1e-12));
  auto bad = q;
  const double inf = INFINITY;
  std::memcpy(bad.data() + 8, &inf, 8);  // component 0's scale
  EXPECT_EQ(detail::dequantize(b, 8, bad, out).code(), ErrorCode::kCorrupt);
  EXPECT_EQ(detail::dequantize(b, 16, q, out).code(), ErrorCode::kCorrupt);  // wrong length for 16 bits
  // Not quantisable: a NaN, or float64 values further apart than DBL_MAX.
  v[3] = NAN;
  EXPECT_LT(detail::quantize(b, 8, bytes_of(v), q), 0);
  v[3] = 0;
  v[2] = -1.7e308;  // both component 0
  v[4] = 1.7e308;
  EXPECT_LT(detail::quantize(b, 8, bytes_of(v), q), 0);
}

}  // namespace
}  // namespace brickfmt
