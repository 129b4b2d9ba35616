// brickfmt/payload.hpp is the builder's and the reader's pipeline: a brick coded by
// encode_payload is byte for byte what build_file stores, with the same record, and
// decode_payload gives the voxels back.
#include "brickfmt/payload.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "memory_source.hpp"

namespace {

using namespace brickfmt;
using brickfmt::testing::MemorySource;
using brickfmt::testing::TempDir;

template <class T>
std::vector<std::byte> smooth_voxels(const Vec3u& dims, std::uint32_t comps) {
  std::vector<T> v(product(dims) * comps);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double x = static_cast<double>(i % dims[0]), z = static_cast<double>(i / (dims[0] * dims[1]));
    v[i] = static_cast<T>(100.0 + 40.0 * std::sin(0.3 * x) * std::cos(0.2 * z) + static_cast<double>((i * 7) % 5));
  }
  std::vector<std::byte> b(v.size() * sizeof(T));
  std::memcpy(b.data(), v.data(), b.size());
  return b;
}

// One volume of exactly one brick (ghost 0), so the file's only brick is the whole volume.
void expect_same_as_builder(VoxelType type, std::uint32_t comps, const CodecChain& chain, const std::string& what) {
  SCOPED_TRACE(what);
  const Vec3u dims{20, 18, 16};
  const std::vector<std::byte> raw =
      type == VoxelType::kF32 ? smooth_voxels<float>(dims, comps) : smooth_voxels<std::uint16_t>(dims, comps);
  VolumeDesc d;
  d.dims = dims;
  d.type = type;
  d.components = comps;
  BuildOptions o;
  o.brick_inner = dims;
  o.ghost = 0;
  o.chain = chain;
  TempDir dir;
  MemorySource src(d, raw);
  auto built = build_file(src, o, dir.file("one.brick"));
  ASSERT_TRUE(built) << built.status().message();
  auto reader = Reader::open(dir.file("one.brick"));
  ASSERT_TRUE(reader);
  ASSERT_EQ(reader->level_count(), 1u);
  const BrickRecord& rec = reader->brick(0, {0, 0, 0});
  std::vector<std::byte> stored;
  ASSERT_TRUE(reader->read_stored_bytes(0, {0, 0, 0}, &stored));

  const PayloadShape shape{type, comps, dims};
  auto e = encode_payload(chain, shape, raw);
  ASSERT_TRUE(e) << e.status().message();
  EXPECT_EQ(e->bytes, stored);
  EXPECT_EQ(e->codec, rec.codec);
  EXPECT_EQ(e->codec_level, rec.codec_level);
  EXPECT_EQ(e->filters, rec.filters);
  EXPECT_EQ(e->checksum, rec.checksum);
  EXPECT_EQ(payload_checksum(stored), rec.checksum);

  std::vector<std::byte> back(shape.raw_bytes());
  ASSERT_TRUE(decode_payload(shape, e->codec, e->filters, e->bytes, back));
  std::vector<std::byte> from_reader(shape.raw_bytes());
  ASSERT_TRUE(reader->read_brick(0, {0, 0, 0}, from_reader, true));
  EXPECT_EQ(back, from_reader);
  if (!e->lossy) {
    EXPECT_EQ(back, raw);
    EXPECT_EQ(e->max_abs_error, 0.0);
  } else {
    EXPECT_GT(e->max_abs_error, 0.0);
    EXPECT_LE(e->max_abs_error, reader->description().lossy->max_abs_error);
  }
}

TEST(Payload, EncodeIsWhatTheBuilderStores) {
  expect_same_as_builder(VoxelType::kU16, 1, CodecChain{}, "default chain");
  expect_same_as_builder(VoxelType::kU16, 3, make_codec_chain(CodecSpec{CodecId::kZstd, 1}, ShuffleMode::kOn),
                         "zstd:1 shuffled, 3 components");
  expect_same_as_builder(VoxelType::kU16, 1, make_codec_chain(CodecSpec{CodecId::kBzip2, 9}, ShuffleMode::kOff),
                         "bzip2:9");
  expect_same_as_builder(VoxelType::kF32, 1, make_codec_chain(CodecSpec{CodecId::kZstd, 1}, ShuffleMode::kAuto, 8),
                         "quantize 8");
  expect_same_as_builder(VoxelType::kF32, 2, make_codec_chain(CodecSpec{CodecId::kZfp, 0, 1e-3}), "zfp");
}

TEST(Payload, ErrorsAreValues) {
  const PayloadShape shape{VoxelType::kU16, 1, {4, 4, 4}};
  std::vector<std::byte> raw(shape.raw_bytes());
  EXPECT_EQ(encode_payload(CodecChain{}, shape, std::span(raw).first(10)).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(encode_payload(make_codec_chain(CodecSpec{CodecId::kZfp, 0, 1e-3}), shape, raw).status().code(),
            ErrorCode::kInvalidArgument);  // lossy chain for integers
  std::vector<std::byte> junk(17, std::byte{0x5a}), out(shape.raw_bytes());
  EXPECT_EQ(decode_payload(shape, CodecId::kZstd, 0, junk, out).code(), ErrorCode::kCorrupt);
  EXPECT_EQ(decode_payload(shape, CodecId::kNone, 0, raw, std::span(out).first(8)).code(), ErrorCode::kInvalidArgument);
}

}  // namespace
