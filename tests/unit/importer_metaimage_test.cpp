// The MetaImage importer: .mha (LOCAL) and .mhd (beside, LIST, pattern),
// every MET_ type including the 4-byte MET_LONG, both byte orders, channels,
// zlib compression, HeaderSize, ASCII data, geometry, and malformed headers.
#include <gtest/gtest.h>

#include "fixtures_util.hpp"
#include "importers/importers.hpp"

namespace {

using brickfmt::ErrorCode;
using brickfmt::VoxelType;
using namespace brickfmt_test;

auto opener(const std::string& path) {
  return [path] { return brickconv::open_metaimage(brickconv::disk_files(), path, {}); };
}

std::string mhd(const std::string& dims, const std::string& type, const std::string& extra, const std::string& file) {
  const int nd = static_cast<int>(std::count(dims.begin(), dims.end(), ' ')) + 1;
  return "ObjectType = Image\nNDims = " + std::to_string(nd) + "\nDimSize = " + dims + "\nElementType = " + type +
         "\n" + extra + "ElementDataFile = " + file + "\n";
}

template <class T>
void check_local(const char* met, VoxelType type, bool big, std::uint32_t channels, bool compressed) {
  SCOPED_TRACE(std::string(met) + (big ? " MSB" : " LSB") + " channels " + std::to_string(channels) +
               (compressed ? " zlib" : ""));
  TempDir dir;
  const auto values = test_values<T>(7 * 5 * 3 * channels);
  auto data = to_bytes(values, big);
  if (compressed) data = zlib_bytes(data);
  std::string extra = std::string("BinaryData = True\nBinaryDataByteOrderMSB = ") + (big ? "True" : "False") +
                      "\nElementNumberOfChannels = " + std::to_string(channels) + "\n";
  if (compressed) extra += "CompressedData = True\nCompressedDataSize = " + std::to_string(data.size()) + "\n";
  write_file(dir.file("a.mha"), concat({text_bytes(mhd("7 5 3", met, extra, "LOCAL")), data}));
  expect_volume(opener(dir.file("a.mha")), native_bytes(values));
  auto in = brickconv::open_metaimage(brickconv::disk_files(), dir.file("a.mha"), {});
  ASSERT_TRUE(in.is_ok());
  EXPECT_EQ((*in)->describe().type, type);
  EXPECT_EQ((*in)->describe().components, channels);
  EXPECT_EQ(meta((*in)->describe(), "source_format"), "metaimage");
  if (sizeof(T) > 1) {
    EXPECT_EQ(meta((*in)->describe(), "original_byte_order"), big ? "big" : "little");
  }
}

TEST(ImporterMetaImage, LocalDataRoundTripsTypesEndiansChannels) {
  for (bool big : {false, true}) {
    for (std::uint32_t ch : {1u, 3u}) {
      for (bool z : {false, true}) {
        check_local<std::uint8_t>("MET_UCHAR", VoxelType::kU8, big, ch, z);
        check_local<std::int8_t>("MET_CHAR", VoxelType::kI8, big, ch, z);
        check_local<std::uint16_t>("MET_USHORT", VoxelType::kU16, big, ch, z);
        check_local<std::int16_t>("MET_SHORT", VoxelType::kI16, big, ch, z);
        check_local<std::uint32_t>("MET_UINT", VoxelType::kU32, big, ch, z);
        check_local<std::int32_t>("MET_INT", VoxelType::kI32, big, ch, z);
        check_local<std::uint32_t>("MET_ULONG", VoxelType::kU32, big, ch, z);  // 4 bytes in MetaIO
        check_local<std::int32_t>("MET_LONG", VoxelType::kI32, big, ch, z);
        check_local<std::uint64_t>("MET_ULONG_LONG", VoxelType::kU64, big, ch, z);
        check_local<std::int64_t>("MET_LONG_LONG", VoxelType::kI64, big, ch, z);
        check_local<float>("MET_FLOAT", VoxelType::kF32, big, ch, z);
        check_local<double>("MET_DOUBLE", VoxelType::kF64, big, ch, z);
      }
    }
  }
}

TEST(ImporterMetaImage, DetachedListPatternHeaderSizeAndText) {
  TempDir dir;
  const auto values = test_values<std::int16_t>(7 * 5 * 3);
  const auto bytes = to_bytes(values, true);
  const std::string msb = "ElementByteOrderMSB = True\n";
  const std::size_t slice = 7 * 5 * 2;
  std::filesystem::create_directories(dir.path() / "sub");
  for (int z = 0; z < 3; ++z) {
    const auto part = std::span(bytes).subspan(z * slice, slice);
    write_file(dir.file("sub/sl" + std::to_string(z + 1) + ".raw"), part);
    write_file(dir.file("sub/c" + std::to_string(z) + ".z"), zlib_bytes(part));
  }
  write_file(dir.file("sub/d.raw"), bytes);
  write_file(dir.file("h.raw"), concat({text_bytes("123456789"), bytes}));
  write_file(dir.file("e.raw"), concat({text_bytes("junk of unknown length"), bytes}));
  write_file(dir.file("d.zraw"), zlib_bytes(bytes));
  std::string text;
  for (auto v : values) text += std::to_string(v) + "\n";
  write_text(dir.file("t.txt"), text);
  write_text(dir.file("one.mhd"), mhd("7 5 3", "MET_SHORT", msb, "sub/d.raw"));
  write_text(dir.file("list.mhd"),
             mhd("7 5 3", "MET_SHORT", msb, "LIST 2D") + "sub/sl1.raw\nsub/sl2.raw\n\nsub/sl3.raw\n");
  write_text(dir.file("pat.mhd"), mhd("7 5 3", "MET_SHORT", msb, "sub/sl%d.raw 1 3 1"));
  write_text(dir.file("patz.mhd"), mhd("7 5 3", "MET_SHORT", msb + "CompressedData = True\n", "sub/c%1d.z 0 2 1 2"));
  write_text(dir.file("hs.mhd"), mhd("7 5 3", "MET_SHORT", msb + "HeaderSize = 9\n", "h.raw"));
  write_text(dir.file("end.mhd"), mhd("7 5 3", "MET_SHORT", msb + "HeaderSize = -1\n", "e.raw"));
  write_text(dir.file("z.mhd"), mhd("7 5 3", "MET_SHORT", msb + "CompressedData = True\n", "d.zraw"));
  write_text(dir.file("t.mhd"), mhd("7 5 3", "MET_SHORT", "BinaryData = False\n", "t.txt"));
  for (const char* f : {"one.mhd", "list.mhd", "pat.mhd", "patz.mhd", "hs.mhd", "end.mhd", "z.mhd", "t.mhd"}) {
    SCOPED_TRACE(f);
    expect_volume(opener(dir.file(f)), native_bytes(values));
  }
  // A compressed stream located from the end of the file by its size.
  const auto z = zlib_bytes(bytes);
  write_file(dir.file("ze.mha"), concat({text_bytes(mhd("7 5 3", "MET_SHORT",
                                                        msb +
                                                            "CompressedData = True\nHeaderSize = -1\n"
                                                            "CompressedDataSize = " +
                                                            std::to_string(z.size()) + "\n",
                                                        "LOCAL")),
                                         text_bytes("padding"), z}));
  expect_volume(opener(dir.file("ze.mha")), native_bytes(values));
}

TEST(ImporterMetaImage, GeometryTwoDimensionsAndMetadata) {
  TempDir dir;
  write_file(
      dir.file("g.mha"),
      concat({text_bytes(mhd("2 3 4", "MET_UCHAR",
                             "ElementSpacing = 0.5 0.25 2\nOffset = 1 -2 3.5\nTransformMatrix = 0 1 0 1 0 0 0 0 -1\n"
                             "AnatomicalOrientation = RAI\nModality = MET_MOD_CT\n",
                             "LOCAL")),
              text_bytes(std::string(24, 'q'))}));
  auto in = brickconv::open_metaimage(brickconv::disk_files(), dir.file("g.mha"), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const auto& d = (*in)->describe();
  EXPECT_EQ(d.spacing, (brickfmt::Vec3d{0.5, 0.25, 2}));
  EXPECT_EQ(d.origin, (brickfmt::Vec3d{1, -2, 3.5}));
  EXPECT_EQ(meta(d, "direction"), "0 1 0 1 0 0 0 0 -1");
  EXPECT_EQ(meta(d, "space"), "RAI");
  EXPECT_EQ(meta(d, "metaimage.Modality"), "MET_MOD_CT");
  EXPECT_EQ(meta(d, "source_file"), "g.mha");

  const auto img = native_bytes(test_values<std::uint16_t>(7 * 5));
  write_file(dir.file("two.mha"),
             concat({text_bytes(mhd("7 5", "MET_USHORT", "ElementSize = 0.3 0.4\nPosition = 5 6\n", "LOCAL")), img}));
  in = brickconv::open_metaimage(brickconv::disk_files(), dir.file("two.mha"), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().dims, (brickfmt::Vec3u{7, 5, 1}));
  EXPECT_EQ((*in)->describe().spacing, (brickfmt::Vec3d{0.3, 0.4, 1}));
  EXPECT_EQ((*in)->describe().origin, (brickfmt::Vec3d{5, 6, 0}));
  expect_volume(opener(dir.file("two.mha")), img);

  write_file(dir.file("zero.mha"), concat({text_bytes(mhd("2 3 4", "MET_UCHAR", "ElementSpacing = 0 1 -2\n", "LOCAL")),
                                           text_bytes(std::string(24, 'q'))}));
  in = brickconv::open_metaimage(brickconv::disk_files(), dir.file("zero.mha"), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().spacing, (brickfmt::Vec3d{1, 1, 2}));
  EXPECT_NE(meta((*in)->describe(), "spacing_warning").find("axis x"), std::string::npos);
}

TEST(ImporterMetaImage, MalformedInputsAreErrors) {
  TempDir dir;
  write_file(dir.file("data.raw"), test_values<std::byte>(20));
  struct Case {
    const char* name;
    std::string text;
    ErrorCode code;
    const char* needle;
  };
  const std::string zs = as_text(zlib_bytes(test_values<std::byte>(20)));
  const Case cases[] = {
      {"garbage",
       "\x7f"
       "ELF\x02\x01 binary garbage without lines",
       ErrorCode::kCorrupt, "Key = Value"},
      {"noeq", "NDims 3\nElementDataFile = LOCAL\n", ErrorCode::kCorrupt, "line 1"},
      {"fields", "NDims = 3\nElementDataFile = LOCAL\n", ErrorCode::kCorrupt, "DimSize"},
      {"count", mhd("7 5", "MET_UCHAR", "NDims = 3\n", "LOCAL"), ErrorCode::kCorrupt, "NDims 3"},
      {"type", mhd("1 1 1", "MET_STRING", "", "LOCAL") + "x", ErrorCode::kUnsupported, "MET_STRING"},
      {"object", "ObjectType = Mesh\n" + mhd("1 1 1", "MET_UCHAR", "", "LOCAL"), ErrorCode::kUnsupported, "Mesh"},
      {"zero", mhd("7 0 3", "MET_UCHAR", "", "LOCAL"), ErrorCode::kCorrupt, "7x0x3"},
      {"overflow", mhd("2000000000 2000000000 2000000000", "MET_UCHAR", "", "LOCAL"), ErrorCode::kCorrupt, "limit"},
      {"short", mhd("7 5 3", "MET_SHORT", "", "LOCAL") + std::string(200, 'x'), ErrorCode::kCorrupt, "210"},
      {"missing", mhd("1 1 1", "MET_UCHAR", "", "absent.raw"), ErrorCode::kIo, "absent.raw"},
      {"wrongdims", mhd("7 5 3", "MET_UCHAR", "", "data.raw"), ErrorCode::kCorrupt, "105"},
      {"channels", mhd("1 1 1", "MET_UCHAR", "ElementNumberOfChannels = 9\n", "LOCAL"), ErrorCode::kUnsupported,
       "1..4"},
      {"time", mhd("2 2 2 5", "MET_UCHAR", "", "LOCAL"), ErrorCode::kUnsupported, "time point"},
      {"zshort", mhd("7 5 3", "MET_UCHAR", "CompressedData = True\n", "LOCAL") + zs, ErrorCode::kCorrupt, "20 decoded"},
      {"zsize", mhd("7 5 3", "MET_UCHAR", "CompressedData = True\nCompressedDataSize = 9999\n", "LOCAL") + zs,
       ErrorCode::kCorrupt, "9999"},
      {"list", mhd("1 1 3", "MET_UCHAR", "", "LIST") + "data.raw\n", ErrorCode::kCorrupt, "3 needed"},
      {"bool", mhd("1 1 1", "MET_UCHAR", "CompressedData = maybe\n", "LOCAL"), ErrorCode::kCorrupt, "True or False"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.file(std::string(c.name) + ".mha");
    write_text(path, c.text);
    auto in = brickconv::open_metaimage(brickconv::disk_files(), path, {});
    brickfmt::Status s = in.is_ok() ? read_volume(**in, 1).status() : in.status();
    ASSERT_FALSE(s.is_ok());
    EXPECT_EQ(s.code(), c.code) << s.message();
    EXPECT_NE(s.message().find(c.needle), std::string::npos) << s.message();
  }
}

}  // namespace
