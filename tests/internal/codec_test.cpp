// Codec, shuffle filter and checksum: round trips, hostile input, and concurrency.
#include "brickfmt/codec.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "codec/checksum.hpp"
#include "codec/codec.hpp"

// The test's own inline copy of xxHash, as an independent reference for checksum64.
#define XXH_INLINE_ALL
#include <xxhash.h>

namespace brickfmt {
namespace {

using Bytes = std::vector<std::byte>;

Bytes random_bytes(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  Bytes b(n);
  for (auto& x : b) x = static_cast<std::byte>(rng() & 0xFF);
  return b;
}

Bytes uint16_ramp(std::size_t count, std::size_t extra_bytes = 0) {
  Bytes b(count * 2 + extra_bytes, std::byte{0x5A});
  for (std::size_t i = 0; i < count; ++i) {
    const auto v = static_cast<std::uint16_t>(1000 + i / 3);
    std::memcpy(b.data() + 2 * i, &v, 2);
  }
  return b;
}

std::vector<CodecSpec> all_specs() {
  return {{CodecId::kNone, 0},  {CodecId::kLz4, 0},    {CodecId::kLz4, 1},   {CodecId::kLz4hc, 0},
          {CodecId::kLz4hc, 1}, {CodecId::kLz4hc, 12}, {CodecId::kZstd, 0},  {CodecId::kZstd, 1},
          {CodecId::kZstd, 19}, {CodecId::kZstd, -5},  {CodecId::kBzip2, 1}, {CodecId::kBzip2, 9}};
}

Bytes compress_or_die(const CodecSpec& spec, const Bytes& raw) {
  Bytes packed(detail::compress_bound(spec, raw.size()));
  auto n = detail::compress(spec, raw, packed);
  EXPECT_TRUE(n.is_ok()) << to_string(spec) << ": " << n.status().message();
  packed.resize(n.is_ok() ? *n : 0);
  return packed;
}

void expect_round_trip(const CodecSpec& spec, const Bytes& raw) {
  SCOPED_TRACE(to_string(spec) + " size " + std::to_string(raw.size()));
  const Bytes packed = compress_or_die(spec, raw);
  Bytes back(raw.size(), std::byte{0xEE});
  const Status s = detail::decompress(spec.id, packed, back);
  ASSERT_TRUE(s.is_ok()) << s.message();
  EXPECT_EQ(back, raw);
}

TEST(Codec, RoundTripsEveryCodecAndShape) {
  const std::vector<Bytes> inputs = {
      Bytes{},
      Bytes{std::byte{0x42}},
      random_bytes(100000, 1),
      Bytes(70000, std::byte{0}),
      uint16_ramp(40000),
      uint16_ramp(777, 1),
      random_bytes(13, 2),
  };
  for (const CodecSpec& spec : all_specs()) {
    for (const Bytes& raw : inputs) expect_round_trip(spec, raw);
  }
}

TEST(Codec, CompressesSmoothDataAndShuffleHelps) {
  const Bytes raw = uint16_ramp(32768);
  Bytes shuffled(raw.size());
  detail::shuffle_bytes(raw, shuffled, 2);
  for (const CodecSpec spec : {CodecSpec{CodecId::kLz4, 0}, CodecSpec{CodecId::kZstd, 0}}) {
    const std::size_t plain = compress_or_die(spec, raw).size();
    const std::size_t filtered = compress_or_die(spec, shuffled).size();
    EXPECT_LT(plain, raw.size()) << to_string(spec);
    EXPECT_LT(filtered, raw.size() / 4) << to_string(spec);
    EXPECT_LT(filtered, plain) << to_string(spec);
  }
}

TEST(Codec, RejectsSmallOutputBufferAndBadLevel) {
  const Bytes raw = random_bytes(1000, 3);
  Bytes small(10);
  auto r = detail::compress({CodecId::kZstd, 0}, raw, small);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
  Bytes out(detail::compress_bound({CodecId::kBzip2, 0}, raw.size()));
  for (const CodecSpec bad :
       {CodecSpec{CodecId::kBzip2, 10}, CodecSpec{CodecId::kLz4hc, 13}, CodecSpec{CodecId::kZstd, 23},
        CodecSpec{CodecId::kLz4, 2}, CodecSpec{static_cast<CodecId>(9), 0}}) {
    auto b = detail::compress(bad, raw, out);
    ASSERT_FALSE(b.is_ok());
    EXPECT_EQ(b.status().code(), ErrorCode::kInvalidArgument);
  }
}

TEST(Codec, TruncatedStreamsAreErrors) {
  const Bytes raw = uint16_ramp(20000);
  for (const CodecSpec& spec : all_specs()) {
    if (spec.id == CodecId::kNone) continue;
    SCOPED_TRACE(to_string(spec));
    const Bytes packed = compress_or_die(spec, raw);
    Bytes out(raw.size());
    for (std::size_t keep : {std::size_t{0}, std::size_t{1}, std::size_t{5}, packed.size() / 2, packed.size() - 1}) {
      const Status s = detail::decompress(spec.id, std::span(packed).first(keep), out);
      EXPECT_EQ(s.code(), ErrorCode::kCorrupt) << "kept " << keep << " bytes";
    }
  }
  Bytes out(4);
  EXPECT_EQ(detail::decompress(CodecId::kNone, Bytes(3), out).code(), ErrorCode::kCorrupt);
}

TEST(Codec, WrongOutputSizeIsAnError) {
  const Bytes raw = uint16_ramp(5000);
  for (const CodecSpec& spec : all_specs()) {
    SCOPED_TRACE(to_string(spec));
    const Bytes packed = compress_or_die(spec, raw);
    for (std::size_t size : {raw.size() - 1, raw.size() + 1, std::size_t{0}}) {
      Bytes out(size);
      const Status s = detail::decompress(spec.id, packed, out);
      EXPECT_EQ(s.code(), ErrorCode::kCorrupt) << "output size " << size;
    }
  }
}

TEST(Codec, TrailingBytesAreAnError) {
  const Bytes raw = uint16_ramp(5000);
  for (const CodecId id : {CodecId::kZstd, CodecId::kBzip2}) {
    Bytes packed = compress_or_die({id, 0}, raw);
    packed.push_back(std::byte{0x11});
    Bytes out(raw.size());
    EXPECT_EQ(detail::decompress(id, packed, out).code(), ErrorCode::kCorrupt) << codec_name(id);
  }
}

// A flipped byte may go unnoticed by the codec (the checksum catches it later), but the
// decoder must then produce exactly the expected size, and must never crash. Run under
// ASan/UBSan (BRICKFMT_SANITIZE) to check the "never out of bounds" part.
TEST(Codec, FlippedBytesNeverCrash) {
  const Bytes raw = uint16_ramp(4096);
  std::mt19937 rng(7);
  for (const CodecSpec& spec : all_specs()) {
    SCOPED_TRACE(to_string(spec));
    const Bytes packed = compress_or_die(spec, raw);
    for (std::size_t pos = 0; pos < packed.size(); pos += 1 + packed.size() / 64) {
      for (const unsigned mask : {0x01u, 0x80u, 0xFFu, static_cast<unsigned>(rng() | 1) & 0xFFu}) {
        Bytes bad = packed;
        bad[pos] ^= static_cast<std::byte>(mask);
        Bytes out(raw.size(), std::byte{0});
        const Status s = detail::decompress(spec.id, bad, out);
        if (!s.is_ok()) {
          EXPECT_EQ(s.code(), ErrorCode::kCorrupt) << s.message();
        }
      }
    }
  }
}

TEST(Codec, GarbageInputNeverCrashes) {
  for (std::uint32_t seed = 0; seed < 50; ++seed) {
    const Bytes junk = random_bytes(1 + seed * 37, seed);
    for (const CodecId id : {CodecId::kLz4, CodecId::kLz4hc, CodecId::kZstd, CodecId::kBzip2}) {
      Bytes out(4096);
      const Status s = detail::decompress(id, junk, out);
      if (!s.is_ok()) {
        EXPECT_EQ(s.code(), ErrorCode::kCorrupt);
      }
    }
  }
}

TEST(Codec, ManyThreadsCompressConcurrently) {
  std::vector<std::thread> threads;
  std::vector<int> failures(8, 0);
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([t, &failures] {
      const std::vector<CodecSpec> specs = all_specs();
      for (int round = 0; round < 12; ++round) {
        const CodecSpec spec = specs[(t + round) % specs.size()];
        Bytes raw = uint16_ramp(8192 + 1000 * t);
        raw[static_cast<std::size_t>(round)] = static_cast<std::byte>(t);
        Bytes packed(detail::compress_bound(spec, raw.size()));
        auto n = detail::compress(spec, raw, packed);
        Bytes back(raw.size());
        if (!n.is_ok() || !detail::decompress(spec.id, std::span(packed).first(*n), back).is_ok() || back != raw) {
          ++failures[t];
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 0; t < 8; ++t) EXPECT_EQ(failures[t], 0) << "thread " << t;
}

TEST(Shuffle, KnownVector) {
  const std::uint16_t values[2] = {0x0102, 0x0304};
  Bytes in(4), out(4), back(4);
  std::memcpy(in.data(), values, 4);  // little-endian: 02 01 04 03
  detail::shuffle_bytes(in, out, 2);
  EXPECT_EQ(out, (Bytes{std::byte{0x02}, std::byte{0x04}, std::byte{0x01}, std::byte{0x03}}));
  detail::unshuffle_bytes(out, back, 2);
  EXPECT_EQ(back, in);
}

TEST(Shuffle, MatchesDefinitionAndRoundTrips) {
  for (const std::size_t elem : {1, 2, 3, 4, 8}) {
    for (const std::size_t size : {0, 1, 7, 16, 31, 63, 64, 127, 128, 129, 1000, 4099, 65536 + 5}) {
      SCOPED_TRACE("elem " + std::to_string(elem) + " size " + std::to_string(size));
      const Bytes in = random_bytes(size, static_cast<std::uint32_t>(size * 10 + elem));
      Bytes out(size), back(size);
      detail::shuffle_bytes(in, out, elem);
      const std::size_t n = size / elem;
      bool ok = true;
      for (std::size_t i = 0; i < n && ok; ++i) {
        for (std::size_t b = 0; b < elem; ++b) ok &= out[b * n + i] == in[i * elem + b];
      }
      for (std::size_t i = n * elem; i < size; ++i) ok &= out[i] == in[i];  // verbatim tail
      EXPECT_TRUE(ok);
      detail::unshuffle_bytes(out, back, elem);
      EXPECT_EQ(back, in);
    }
  }
}

TEST(CodecSpecText, AcceptsDocumentedForms) {
  const std::pair<const char*, std::string> cases[] = {
      {"none", "none"},       {"lz4", "lz4"},           {"lz4:1", "lz4"},     {"lz4hc", "lz4hc:9"},
      {"lz4hc:1", "lz4hc:1"}, {"lz4hc:12", "lz4hc:12"}, {"zstd", "zstd:3"},   {"zstd:19", "zstd:19"},
      {"zstd:-7", "zstd:-7"}, {"zstd:22", "zstd:22"},   {"bzip2", "bzip2:9"}, {"bzip2:1", "bzip2:1"},
  };
  for (const auto& [text, canonical] : cases) {
    auto spec = parse_codec_spec(text);
    ASSERT_TRUE(spec.is_ok()) << text << ": " << spec.status().message();
    EXPECT_EQ(to_string(*spec), canonical) << text;
    auto again = parse_codec_spec(to_string(*spec));  // the canonical form parses to itself
    ASSERT_TRUE(again.is_ok());
    EXPECT_EQ(again->id, spec->id);
    EXPECT_EQ(again->level, spec->level);
  }
  EXPECT_EQ(to_string({CodecId::kZstd, 0}), "zstd:3");
  EXPECT_EQ(to_string({CodecId::kBzip2, 0}), "bzip2:9");
}

TEST(CodecSpecText, RejectsOtherForms) {
  for (const char* text :
       {"",      "zip",   "ZSTD",    "zstd:",    "zstd:0",  "zstd:23",  "zstd:-8", "zstd:3x", "zstd: 3", "zstd:3:4",
        "lz4:2", "lz4:0", "lz4hc:0", "lz4hc:13", "bzip2:0", "bzip2:10", "none:1",  " lz4",    "lz4 ",    ":3"}) {
    auto spec = parse_codec_spec(text);
    ASSERT_FALSE(spec.is_ok()) << '"' << text << '"';
    EXPECT_EQ(spec.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(spec.status().message().find("lz4hc[:1..12]"), std::string::npos);
  }
}

TEST(CodecSpecText, NamesIdsAndDefaults) {
  CodecId id;
  for (std::uint8_t i = 0; i <= 4; ++i) ASSERT_TRUE(codec_id_from_u8(i, &id));
  EXPECT_TRUE(codec_id_from_u8(5, &id));  // zfp (format 1.2)
  EXPECT_EQ(id, CodecId::kZfp);
  EXPECT_FALSE(codec_id_from_u8(6, &id));
  EXPECT_FALSE(codec_id_from_u8(255, &id));
  EXPECT_STREQ(codec_name(CodecId::kLz4hc), "lz4hc");
  EXPECT_EQ(default_codec_level(CodecId::kNone), 0);
  EXPECT_EQ(default_codec_level(CodecId::kLz4), 1);
  EXPECT_EQ(default_codec_level(CodecId::kLz4hc), 9);
  EXPECT_EQ(default_codec_level(CodecId::kZstd), 3);
  EXPECT_EQ(default_codec_level(CodecId::kBzip2), 9);
}

TEST(Checksum, IsXxh3SeedZero) {
  const std::string text = "brickfmt: a bricked multiresolution volume file format";
  const auto bytes = std::as_bytes(std::span(text));
  EXPECT_EQ(detail::checksum64(bytes), XXH3_64bits(text.data(), text.size()));
  EXPECT_EQ(detail::checksum64({}), XXH3_64bits(nullptr, 0));
  // Pinned value: XXH3-64 of the empty input, seed 0, from the xxHash reference.
  EXPECT_EQ(detail::checksum64({}), 0x2D06800538D394C2ull);
  const Bytes big = random_bytes(1 << 20, 9);
  EXPECT_EQ(detail::checksum64(big), XXH3_64bits(big.data(), big.size()));
}

}  // namespace
}  // namespace brickfmt
