// The capture interposer's pure parts: BRICK_CAPTURE parsing, name matching and naming,
// and the reorder buffer that turns writes at offsets into the builder's in-order bytes.
#include <gtest/gtest.h>

#include <numeric>
#include <random>

#include "capture_config.hpp"
#include "reorder_buffer.hpp"

namespace brickcapture {
namespace {

TEST(CaptureConfig, ParsesTheCaptureKeysAndPassesTheRestToTheStream) {
  auto c = parse_capture_config(
      "pattern=out_*.raw;dims=256,256,128;type=f32;offset=1k;passthrough=0;codec=zstd:1;brick=32;reorder=1MiB");
  ASSERT_TRUE(c.is_ok()) << c.status().message();
  EXPECT_EQ(c->dims, (brickfmt::Vec3u{256, 256, 128}));
  EXPECT_EQ(c->type, brickfmt::VoxelType::kF32);
  EXPECT_EQ(c->offset, 1024u);
  EXPECT_FALSE(c->passthrough);
  EXPECT_EQ(c->reorder_limit(), 1u << 20);
  EXPECT_EQ(parse_capture_config("pattern=a;dims=1,1,1;type=u8")->reorder_limit(), ~std::uint64_t{0});  // tee: ranges
  EXPECT_EQ(parse_capture_config("pattern=a;dims=1,1,1;type=u8;passthrough=0")->reorder_limit(), 64u << 20);
  EXPECT_EQ(c->volume_bytes(), 256ull * 256 * 128 * 4);
  EXPECT_EQ(c->stream_option_list(), "codec=zstd:1;brick=32;threads=1;");  // one helper thread by default
  EXPECT_EQ(parse_capture_config("pattern=a;dims=1,1,1;type=u8;threads=4")->stream_option_list(), "threads=4;");
  for (const char* bad :
       {"dims=1,1,1;type=u8", "pattern=a;type=u8", "pattern=a;dims=1,1,1", "pattern=a;dims=0,1,1;type=u8",
        "pattern=a;dims=1,1;type=u8", "pattern=a;dims=1,1,1;type=u9", "pattern=a;dims=1,1,1;type=u8;passthrough=2",
        "pattern=a;dims=1,1,1;type=u8;components=5", "pattern=a;dims=1,1,1;type=u8;manifest=x",
        "pattern=a;dims=1,1,1;type=u8;oops", "pattern=a;dims=4294967296,4294967296,4294967296;type=f64"}) {
    EXPECT_FALSE(parse_capture_config(bad).is_ok()) << bad;
  }
}

TEST(CaptureConfig, MatchesNamesAndNamesOutputs) {
  auto c = *parse_capture_config("pattern=out_*.raw;dims=1,1,1;type=u8");
  EXPECT_TRUE(matches_pattern(c, "out_0001.raw", "/w"));
  EXPECT_TRUE(matches_pattern(c, "/data/run/out_7.raw", "/w"));
  EXPECT_FALSE(matches_pattern(c, "out_0001.raw.bak", "/w"));
  EXPECT_FALSE(matches_pattern(c, "/data/out_/x.raw", "/w"));
  auto d = *parse_capture_config("pattern=run/*/out_*.raw;dims=1,1,1;type=u8");
  EXPECT_TRUE(matches_pattern(d, "run/a/out_1.raw", "/w"));
  EXPECT_TRUE(matches_pattern(d, "/w/run/a/out_1.raw", "/w"));
  EXPECT_TRUE(matches_pattern(d, "./run/b/../a/out_1.raw", "/w"));
  EXPECT_FALSE(matches_pattern(d, "run/a/b/out_1.raw", "/w"));  // * stays within one directory
  EXPECT_EQ(step_index_from_name("dir/out_0042.raw"), 42);
  EXPECT_EQ(step_index_from_name("t12_step0007.raw"), 7);
  EXPECT_EQ(step_index_from_name("final.raw"), -1);
  EXPECT_EQ(brick_path_for(c, "/data/out_0042.raw"), "/data/out_0042.brick");
  EXPECT_EQ(default_series_path(c, "/data"), "/data/out.series.json");
  auto e = *parse_capture_config("pattern=*.dat;dims=1,1,1;type=u8;dir=/b");
  EXPECT_EQ(brick_path_for(e, "/data/x.dat"), "/b/x.brick");
  EXPECT_EQ(default_series_path(e, "/data"), "/b/capture.series.json");
}

// Feeds `order` (offset, length) pieces of `data` and returns what reached the sink.
std::vector<std::byte> feed(ReorderBuffer& rb, const std::vector<std::byte>& file,
                            const std::vector<std::pair<std::size_t, std::size_t>>& order, brickfmt::Status* last) {
  std::vector<std::byte> out;
  auto sink = [&](std::uint64_t at, const std::byte* p, std::size_t n) {
    EXPECT_EQ(at, out.size());
    if (p) {
      out.insert(out.end(), p, p + n);
    } else {  // a range held without its bytes: they are in the file, after the header
      out.insert(out.end(), file.begin() + 64 + static_cast<std::ptrdiff_t>(at),
                 file.begin() + 64 + static_cast<std::ptrdiff_t>(at + n));
    }
    return brickfmt::Status::ok();
  };
  for (auto [at, n] : order) {
    *last = rb.write(at, file.data() + at, n, sink);
    if (!last->is_ok()) break;
  }
  return out;
}

TEST(ReorderBuffer, DeliversVoxelBytesInOrderWhateverTheWriteOrder) {
  std::vector<std::byte> file(64 + 1000 + 17);  // header, volume, trailing bytes
  for (std::size_t i = 0; i < file.size(); ++i) file[i] = static_cast<std::byte>(i * 31 + 7);
  const std::vector<std::byte> volume(file.begin() + 64, file.begin() + 64 + 1000);
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<std::pair<std::size_t, std::size_t>> pieces;
    for (std::size_t at = 0; at < file.size();) {
      const std::size_t n = std::min<std::size_t>(file.size() - at, 1 + rng() % 97);
      pieces.emplace_back(at, n);
      at += n;
    }
    std::shuffle(pieces.begin(), pieces.end(), rng);
    ReorderBuffer rb(64, 1000, 1000, /*keep_bytes=*/trial % 2 == 0);
    brickfmt::Status st;
    EXPECT_EQ(feed(rb, file, pieces, &st), volume);
    EXPECT_TRUE(st.is_ok()) << st.message();
    EXPECT_TRUE(rb.complete());
    EXPECT_EQ(rb.held(), 0u);
  }
}

TEST(ReorderBuffer, LaterWritesWinWhereHeldWritesOverlap) {
  std::vector<std::byte> a(100, std::byte{1}), b(100, std::byte{2});
  ReorderBuffer rb(0, 100, 100);
  std::vector<std::byte> out;
  auto sink = [&](std::uint64_t, const std::byte* p, std::size_t n) {
    out.insert(out.end(), p, p + n);
    return brickfmt::Status::ok();
  };
  ASSERT_TRUE(rb.write(50, a.data(), 50, sink).is_ok());  // [50, 100) = 1
  ASSERT_TRUE(rb.write(60, b.data(), 10, sink).is_ok());  // [60, 70) = 2, newer
  EXPECT_EQ(rb.held(), 50u);
  ASSERT_TRUE(rb.write(0, a.data(), 50, sink).is_ok());  // fills the gap: all delivered
  ASSERT_EQ(out.size(), 100u);
  for (std::size_t i = 0; i < 100; ++i) EXPECT_EQ(out[i], std::byte(i >= 60 && i < 70 ? 2 : 1)) << i;
}

TEST(ReorderBuffer, RefusesRewritesAndHoldingTooMuch) {
  std::vector<std::byte> d(100, std::byte{9});
  auto sink = [](std::uint64_t, const std::byte*, std::size_t) { return brickfmt::Status::ok(); };
  ReorderBuffer rb(10, 100, 30);
  EXPECT_TRUE(rb.write(0, d.data(), 5, sink).is_ok());   // all header: ignored
  EXPECT_TRUE(rb.write(0, d.data(), 40, sink).is_ok());  // header + voxel bytes 0..29
  EXPECT_TRUE(rb.write(0, d.data(), 10, sink).is_ok());  // rewriting the header is fine
  EXPECT_EQ(rb.handed_on(), 30u);
  const brickfmt::Status rewrite = rb.write(35, d.data(), 10, sink);  // voxel bytes 25..34: 25..29 gone
  EXPECT_EQ(rewrite.code(), brickfmt::ErrorCode::kUnsupported);
  EXPECT_NE(rewrite.message().find("rewrote voxel bytes 25..29"), std::string::npos) << rewrite.message();
  ReorderBuffer small(0, 100, 30);
  EXPECT_TRUE(small.write(50, d.data(), 30, sink).is_ok());  // 30 held: at the limit
  const brickfmt::Status more = small.write(90, d.data(), 1, sink);
  EXPECT_EQ(more.code(), brickfmt::ErrorCode::kUnsupported);
  EXPECT_NE(more.message().find("reorder=30"), std::string::npos);
  ReorderBuffer none(0, 100, 0);  // reorder=0: strictly sequential
  EXPECT_FALSE(none.write(1, d.data(), 1, sink).is_ok());
  EXPECT_TRUE(none.write(0, d.data(), 100, sink).is_ok());
  EXPECT_TRUE(none.write(100, d.data(), 50, sink).is_ok());  // past the volume: trailing, ignored
  EXPECT_TRUE(none.complete());
}

TEST(ReorderBuffer, ASinkErrorStopsTheWrite) {
  std::vector<std::byte> d(10);
  ReorderBuffer rb(0, 10, 10);
  auto broken = [](std::uint64_t, const std::byte*, std::size_t) { return brickfmt::io_error("queue gone"); };
  EXPECT_EQ(rb.write(0, d.data(), 10, broken).code(), brickfmt::ErrorCode::kIo);
}

}  // namespace
}  // namespace brickcapture
