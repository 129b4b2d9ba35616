// The raw importer and format detection: values round-trip for every type,
// both byte orders and interleaved components; bad flags and short files
// give errors that name the flags and both sizes.
#include <gtest/gtest.h>

#include "fixtures_util.hpp"
#include "importers/importers.hpp"
#include "volume_input.hpp"

namespace {

using brickconv::ImportOptions;
using brickfmt::ErrorCode;
using brickfmt::product;
using brickfmt::VoxelType;
using namespace brickfmt_test;

ImportOptions raw_options(brickfmt::Vec3u dims, VoxelType type, std::uint32_t comps = 1, bool big = false) {
  ImportOptions o;
  o.dims = dims;
  o.type = type;
  o.components = comps;
  o.big_endian = big;
  return o;
}

template <class T>
void check_round_trip(VoxelType type, brickfmt::Vec3u dims, std::uint32_t comps, bool big) {
  SCOPED_TRACE(std::string(voxel_type_name(type)) + (big ? " big" : " little") + " comps " + std::to_string(comps));
  TempDir dir;
  const auto values = test_values<T>(product(dims) * comps);
  const std::string path = dir.file("v.raw");
  write_file(path, to_bytes(values, big));
  const auto options = raw_options(dims, type, comps, big);
  expect_volume([&] { return brickconv::open_raw(brickconv::disk_files(), path, options); }, native_bytes(values));
  auto in = brickconv::open_raw(brickconv::disk_files(), path, options);
  ASSERT_TRUE(in.is_ok());
  EXPECT_EQ((*in)->describe().dims, dims);
  EXPECT_EQ((*in)->describe().type, type);
  EXPECT_EQ((*in)->describe().components, comps);
  EXPECT_EQ(meta((*in)->describe(), "original_byte_order"), big ? "big" : "little");
  EXPECT_EQ(meta((*in)->describe(), "source_format"), "raw");
  EXPECT_EQ(meta((*in)->describe(), "source_file"), "v.raw");
}

TEST(ImporterRaw, RoundTripsTypesEndiansAndComponents) {
  for (bool big : {false, true}) {
    for (std::uint32_t comps : {1u, 3u}) {
      check_round_trip<std::uint8_t>(VoxelType::kU8, {7, 5, 3}, comps, big);
      check_round_trip<std::int8_t>(VoxelType::kI8, {7, 5, 3}, comps, big);
      check_round_trip<std::uint16_t>(VoxelType::kU16, {7, 5, 3}, comps, big);
      check_round_trip<std::int16_t>(VoxelType::kI16, {7, 5, 3}, comps, big);
      check_round_trip<std::uint32_t>(VoxelType::kU32, {7, 5, 3}, comps, big);
      check_round_trip<std::int32_t>(VoxelType::kI32, {7, 5, 3}, comps, big);
      check_round_trip<std::uint64_t>(VoxelType::kU64, {7, 5, 3}, comps, big);
      check_round_trip<std::int64_t>(VoxelType::kI64, {7, 5, 3}, comps, big);
      check_round_trip<float>(VoxelType::kF32, {7, 5, 3}, comps, big);
      check_round_trip<double>(VoxelType::kF64, {7, 5, 3}, comps, big);
    }
  }
}

TEST(ImporterRaw, OneSliceAndOneVoxel) {
  check_round_trip<std::uint16_t>(VoxelType::kU16, {7, 5, 1}, 1, false);
  check_round_trip<float>(VoxelType::kF32, {1, 1, 1}, 1, true);
}

TEST(ImporterRaw, OffsetSkipsHeaderAndSpacingIsTaken) {
  TempDir dir;
  const auto values = test_values<std::int16_t>(7 * 5 * 3);
  const std::string path = dir.file("h.raw");
  write_file(path, concat({text_bytes("HEADER-17-BYTES!!"), to_bytes(values, true)}));
  auto o = raw_options({7, 5, 3}, VoxelType::kI16, 1, true);
  o.offset = 17;
  o.spacing = brickfmt::Vec3d{0.5, 0.25, 2.0};
  expect_volume([&] { return brickconv::open_raw(brickconv::disk_files(), path, o); }, native_bytes(values));
  auto in = brickconv::open_raw(brickconv::disk_files(), path, o);
  ASSERT_TRUE(in.is_ok());
  EXPECT_EQ((*in)->describe().spacing, (brickfmt::Vec3d{0.5, 0.25, 2.0}));
  EXPECT_EQ(meta((*in)->describe(), "raw_header_bytes"), "17");
}

TEST(ImporterRaw, MissingDimsOrTypeNamesTheFlags) {
  TempDir dir;
  write_text(dir.file("x.raw"), "0123456789");
  ImportOptions o;
  auto r = brickconv::open_raw(brickconv::disk_files(), dir.file("x.raw"), o);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("--dims"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("--type"), std::string::npos) << r.status().message();
  o.dims = brickfmt::Vec3u{2, 5, 1};
  r = brickconv::open_raw(brickconv::disk_files(), dir.file("x.raw"), o);
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("--type"), std::string::npos) << r.status().message();
}

TEST(ImporterRaw, ShortFileGivesBothSizes) {
  TempDir dir;
  write_file(dir.file("s.raw"), to_bytes(test_values<std::uint16_t>(100), false));
  auto o = raw_options({7, 5, 3}, VoxelType::kU16);  // needs 210 bytes, file has 200
  auto r = brickconv::open_raw(brickconv::disk_files(), dir.file("s.raw"), o);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kCorrupt);
  EXPECT_NE(r.status().message().find("200"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("210"), std::string::npos) << r.status().message();
  o.dims = brickfmt::Vec3u{10, 10, 1};
  o.offset = 1;  // 201 > 200
  r = brickconv::open_raw(brickconv::disk_files(), dir.file("s.raw"), o);
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("201"), std::string::npos) << r.status().message();
}

TEST(ImporterRaw, BadDimsAndComponentsAreInvalidArguments) {
  TempDir dir;
  write_text(dir.file("x.raw"), "0123456789");
  for (brickfmt::Vec3u dims :
       {brickfmt::Vec3u{0, 1, 1}, brickfmt::Vec3u{1u << 31, 1u << 31, 1u << 31}, brickfmt::Vec3u{~0ull, 2, 2}}) {
    auto r = brickconv::open_raw(brickconv::disk_files(), dir.file("x.raw"), raw_options(dims, VoxelType::kU8));
    ASSERT_FALSE(r.is_ok());
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument) << r.status().message();
  }
  auto r = brickconv::open_raw(brickconv::disk_files(), dir.file("x.raw"), raw_options({1, 1, 1}, VoxelType::kU8, 5));
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
}

TEST(ImporterRaw, MissingFileIsAnIoError) {
  TempDir dir;
  auto r = brickconv::open_raw(brickconv::disk_files(), dir.file("none.raw"), raw_options({1, 1, 1}, VoxelType::kU8));
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kIo);
  EXPECT_NE(r.status().message().find("none.raw"), std::string::npos);
}

TEST(ImporterRaw, BadSlabRequestsAreRejected) {
  TempDir dir;
  write_file(dir.file("v.raw"), to_bytes(test_values<std::uint8_t>(7 * 5 * 3), false));
  auto in = brickconv::open_raw(brickconv::disk_files(), dir.file("v.raw"), raw_options({7, 5, 3}, VoxelType::kU8));
  ASSERT_TRUE(in.is_ok());
  std::vector<std::byte> buf(35);
  EXPECT_EQ((*in)->read_slab(3, 1, buf).code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ((*in)->read_slab(2, 2, buf).code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ((*in)->read_slab(0, 1, std::span(buf).first(34)).code(), ErrorCode::kInvalidArgument);
  EXPECT_TRUE((*in)->read_slab(2, 1, buf).is_ok());
  EXPECT_TRUE((*in)->read_slab(0, 1, buf).is_ok());  // raw files may be read in any order
}

TEST(ImporterRegistry, ListsEveryImporterOnce) {
  std::vector<std::string> names;
  for (const auto& i : brickconv::importers()) names.emplace_back(i.name);
  EXPECT_EQ(names, (std::vector<std::string>{"synthetic", "nrrd", "metaimage", "nifti", "netcdf", "hdf5", "dicom",
                                             "imagestack", "raw"}));
}

TEST(ImporterRegistry, DetectsRawOnlyWithDimsOrType) {
  TempDir dir;
  const auto values = test_values<std::uint16_t>(7 * 5 * 3);
  write_file(dir.file("v.dat"), to_bytes(values, false));
  auto r = brickconv::open_volume(dir.file("v.dat"), "", {});
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kUnsupported);
  EXPECT_NE(r.status().message().find("--dims"), std::string::npos);
  auto o = raw_options({7, 5, 3}, VoxelType::kU16);
  r = brickconv::open_volume(dir.file("v.dat"), "", o);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ((*r)->format_name(), "raw");
  r = brickconv::open_volume(dir.file("v.dat"), "raw", {});
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
  r = brickconv::open_volume(dir.file("v.dat"), "tiff", o);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("nrrd"), std::string::npos);
  r = brickconv::open_volume(dir.file("missing.dat"), "", o);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kIo);
}

TEST(ImporterRegistry, DetectsHeaderFormatsAndSynthetic) {
  TempDir dir;
  write_text(dir.file("a.nhdr"),
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 1\nencoding: raw\ndata file: a.raw\n");
  write_text(dir.file("a.raw"), "abcd");
  write_text(dir.file("noext"), "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 1\nencoding: raw\n\nabcd");
  write_text(dir.file("b.mha"), "NDims = 2\nDimSize = 2 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\nabcd");
  for (const char* f : {"a.nhdr", "noext", "b.mha"}) {
    auto r = brickconv::open_volume(dir.file(f), "", {});
    ASSERT_TRUE(r.is_ok()) << f << ": " << r.status().message();
    auto all = read_volume(**r, 1);
    ASSERT_TRUE(all.is_ok());
    EXPECT_EQ(*all, text_bytes("abcd"));
  }
  auto s = brickconv::open_volume("synth:ramp:4x3x2:u8", "", {});
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  EXPECT_EQ((*s)->format_name(), "synthetic");
  // A header contradicted by --dims is an error, not a silent raw read.
  auto o = raw_options({4, 1, 1}, VoxelType::kU8);
  auto r = brickconv::open_volume(dir.file("noext"), "", o);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
  r = brickconv::open_volume(dir.file("noext"), "raw", o);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
}

}  // namespace
