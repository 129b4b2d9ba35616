// Every single-byte corruption of a small file is either rejected with a clear
// error or (in payload padding) harmless — never a crash, never wrong voxels
// returned as if correct.
#include <gtest/gtest.h>

#include <fstream>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "memory_source.hpp"

namespace brickfmt {
namespace {

std::vector<std::byte> small_file(testing::TempDir& tmp) {
  VolumeDesc desc;
  desc.dims = {13, 9, 7};
  desc.type = VoxelType::kI16;  // a compact histogram keeps the index (and the test) small
  desc.components = 2;
  std::vector<std::int16_t> v(product(desc.dims) * 2);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::int16_t>(i % 37) - 18;
  testing::MemorySource src(desc, testing::to_bytes(v));
  BuildOptions opt;
  opt.brick_inner = {4, 4, 4};
  opt.chain.codec = *parse_codec_spec("zstd:1");
  set_metadata(opt.extra_metadata, "note", "corruption test");
  EXPECT_TRUE(build_file(src, opt, tmp.file("s.brick")));
  std::ifstream f(tmp.file("s.brick"), std::ios::binary);
  std::string s((std::istreambuf_iterator<char>(f)), {});
  std::vector<std::byte> b(s.size());
  std::memcpy(b.data(), s.data(), s.size());
  return b;
}

// Opens the bytes and decodes every brick; true when everything succeeded.
bool read_everything(const std::vector<std::byte>& bytes, std::vector<std::vector<std::byte>>* out,
                     std::string* error) {
  auto r = Reader::open(make_memory_file(bytes));
  if (!r) {
    *error = r.status().message();
    return false;
  }
  for (std::size_t k = 0; k < r->level_count(); ++k) {
    const Vec3u g = r->level(k).brick_grid;
    for (std::uint64_t z = 0; z < g[2]; ++z)
      for (std::uint64_t y = 0; y < g[1]; ++y)
        for (std::uint64_t x = 0; x < g[0]; ++x) {
          std::vector<std::byte> b(r->brick_bytes(k, {x, y, z}, true));
          if (Status s = r->read_brick(k, {x, y, z}, b, true); !s) {
            *error = s.message();
            return false;
          }
          if (out) out->push_back(std::move(b));
        }
  }
  return true;
}

TEST(Corruption, EveryFlippedByteIsDetectedOrHarmless) {
  testing::TempDir tmp;
  const auto good = small_file(tmp);
  std::vector<std::vector<std::byte>> reference;
  std::string error;
  ASSERT_TRUE(read_everything(good, &reference, &error)) << error;
  auto reader = Reader::open(make_memory_file(good));
  ASSERT_TRUE(reader);
  const std::uint64_t payload = reader->payload_offset();
  int detected = 0, harmless = 0;
  std::uint64_t index_bytes = 0;
  std::memcpy(&index_bytes, good.data() + 24, 8);  // superblock: index length
  const std::uint64_t index_end = 64 + index_bytes;
  for (std::size_t i = 0; i < good.size(); ++i) {
    // The zero padding before the payloads is sampled sparsely; every other byte is flipped.
    if (i >= index_end && i < payload && i % 61 != 0) continue;
    auto bad = good;
    bad[i] ^= std::byte{0x5a};
    std::vector<std::vector<std::byte>> got;
    if (read_everything(bad, &got, &error)) {
      // Only the zero padding between the index and the payloads is not covered.
      ASSERT_EQ(got, reference) << "byte " << i << " changed voxels silently";
      ASSERT_LT(i, payload) << "payload byte " << i << " flipped without detection";
      ++harmless;
    } else {
      ASSERT_FALSE(error.empty());
      ++detected;
    }
  }
  EXPECT_GT(detected, 0);
  // Harmless flips can only be padding; the padding is smaller than the alignment.
  EXPECT_LT(harmless, 4096);
}

TEST(Corruption, EveryTruncationIsDetected) {
  testing::TempDir tmp;
  const auto good = small_file(tmp);
  for (std::size_t n = 0; n < good.size(); n += (n < 256 ? 1 : 97)) {
    std::vector<std::byte> cut(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n));
    std::string error;
    ASSERT_FALSE(read_everything(cut, nullptr, &error)) << "truncated to " << n;
    ASSERT_FALSE(error.empty());
  }
}

TEST(Corruption, MessagesSayWhere) {
  testing::TempDir tmp;
  const auto good = small_file(tmp);
  auto r = Reader::open(make_memory_file(good));
  ASSERT_TRUE(r);
  const BrickRecord& rec = r->brick(0, {1, 1, 0});
  ASSERT_FALSE(rec.is_constant());
  auto bad = good;
  bad[rec.offset + rec.stored_bytes / 2] ^= std::byte{1};
  auto rb = Reader::open(make_memory_file(bad));
  ASSERT_TRUE(rb);
  std::vector<std::byte> b(rb->brick_bytes(0, {1, 1, 0}, true));
  const Status s = rb->read_brick(0, {1, 1, 0}, b, true);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.code(), ErrorCode::kCorrupt);
  EXPECT_NE(s.message().find("level 0 brick (1,1,0)"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("offset " + std::to_string(rec.offset)), std::string::npos) << s.message();
}

TEST(Corruption, NewerMajorVersionIsUnsupported) {
  testing::TempDir tmp;
  auto bytes = small_file(tmp);
  bytes[8] = std::byte{2};  // version_major, low byte
  auto r = Reader::open(make_memory_file(bytes));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kUnsupported);
}

}  // namespace
}  // namespace brickfmt
