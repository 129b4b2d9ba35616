// The NRRD importer: attached and detached data, raw/gzip/text encodings,
// LIST and %d-pattern file sets, byte and line skips, geometry and metadata,
// malformed headers; and, when teem's unu is installed, files it wrote.
#include <gtest/gtest.h>

#include "fixtures_util.hpp"
#include "importers/importers.hpp"

namespace {

using brickfmt::ErrorCode;
using brickfmt::VoxelType;
using namespace brickfmt_test;

auto opener(const std::string& path) {
  return [path] { return brickconv::open_nrrd(brickconv::disk_files(), path, {}); };
}

std::string header(const std::string& type, const std::string& sizes, int dim, const std::string& encoding,
                   const std::string& extra = "") {
  return "NRRD0005\n# a comment\ntype: " + type + "\ndimension: " + std::to_string(dim) + "\nsizes: " + sizes +
         "\nencoding: " + encoding + "\n" + extra;
}

template <class T>
void check_attached(const std::string& nrrd_type, VoxelType type, bool big, std::uint32_t comps) {
  SCOPED_TRACE(nrrd_type + (big ? " big" : " little") + " comps " + std::to_string(comps));
  TempDir dir;
  const auto values = test_values<T>(7 * 5 * 3 * comps);
  const std::string sizes = comps > 1 ? std::to_string(comps) + " 7 5 3" : "7 5 3";
  const std::string kinds = comps > 1 ? "kinds: 3-vector domain domain domain\n" : "";
  const std::string endian = std::string("endian: ") + (big ? "big" : "little") + "\n";
  write_file(dir.file("a.nrrd"),
             concat({text_bytes(header(nrrd_type, sizes, comps > 1 ? 4 : 3, "raw", endian + kinds) + "\n"),
                     to_bytes(values, big)}));
  expect_volume(opener(dir.file("a.nrrd")), native_bytes(values));
  auto in = brickconv::open_nrrd(brickconv::disk_files(), dir.file("a.nrrd"), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const auto& d = (*in)->describe();
  EXPECT_EQ(d.dims, (brickfmt::Vec3u{7, 5, 3}));
  EXPECT_EQ(d.type, type);
  EXPECT_EQ(d.components, comps);
  if (sizeof(T) > 1) {
    EXPECT_EQ(meta(d, "original_byte_order"), big ? "big" : "little");
  }
  EXPECT_EQ(meta(d, "source_format"), "nrrd");
  EXPECT_EQ(meta(d, "source_file"), "a.nrrd");
}

TEST(ImporterNrrd, AttachedRawRoundTripsTypesEndiansComponents) {
  for (bool big : {false, true}) {
    for (std::uint32_t comps : {1u, 3u}) {
      check_attached<std::uint8_t>("uchar", VoxelType::kU8, big, comps);
      check_attached<std::int8_t>("signed char", VoxelType::kI8, big, comps);
      check_attached<std::int16_t>("short", VoxelType::kI16, big, comps);
      check_attached<std::uint16_t>("ushort", VoxelType::kU16, big, comps);
      check_attached<std::int32_t>("int", VoxelType::kI32, big, comps);
      check_attached<std::uint32_t>("uint", VoxelType::kU32, big, comps);
      check_attached<std::int64_t>("long long", VoxelType::kI64, big, comps);
      check_attached<std::uint64_t>("ulonglong", VoxelType::kU64, big, comps);
      check_attached<float>("float", VoxelType::kF32, big, comps);
      check_attached<double>("double", VoxelType::kF64, big, comps);
    }
  }
}

TEST(ImporterNrrd, AcceptsEveryTypeSpelling) {
  const std::pair<const char*, VoxelType> spellings[] = {{"signed char", VoxelType::kI8},
                                                         {"int8", VoxelType::kI8},
                                                         {"int8_t", VoxelType::kI8},
                                                         {"uchar", VoxelType::kU8},
                                                         {"unsigned char", VoxelType::kU8},
                                                         {"uint8", VoxelType::kU8},
                                                         {"uint8_t", VoxelType::kU8},
                                                         {"short", VoxelType::kI16},
                                                         {"short int", VoxelType::kI16},
                                                         {"signed short", VoxelType::kI16},
                                                         {"signed short int", VoxelType::kI16},
                                                         {"int16", VoxelType::kI16},
                                                         {"int16_t", VoxelType::kI16},
                                                         {"ushort", VoxelType::kU16},
                                                         {"unsigned short", VoxelType::kU16},
                                                         {"unsigned short int", VoxelType::kU16},
                                                         {"uint16", VoxelType::kU16},
                                                         {"uint16_t", VoxelType::kU16},
                                                         {"int", VoxelType::kI32},
                                                         {"signed int", VoxelType::kI32},
                                                         {"int32", VoxelType::kI32},
                                                         {"int32_t", VoxelType::kI32},
                                                         {"uint", VoxelType::kU32},
                                                         {"unsigned int", VoxelType::kU32},
                                                         {"uint32", VoxelType::kU32},
                                                         {"uint32_t", VoxelType::kU32},
                                                         {"longlong", VoxelType::kI64},
                                                         {"long long", VoxelType::kI64},
                                                         {"long long int", VoxelType::kI64},
                                                         {"signed long long", VoxelType::kI64},
                                                         {"signed long long int", VoxelType::kI64},
                                                         {"int64", VoxelType::kI64},
                                                         {"int64_t", VoxelType::kI64},
                                                         {"ulonglong", VoxelType::kU64},
                                                         {"unsigned long long", VoxelType::kU64},
                                                         {"unsigned long long int", VoxelType::kU64},
                                                         {"uint64", VoxelType::kU64},
                                                         {"uint64_t", VoxelType::kU64},
                                                         {"float", VoxelType::kF32},
                                                         {"double", VoxelType::kF64}};
  TempDir dir;
  for (const auto& [name, type] : spellings) {
    write_text(dir.file("t.nrrd"), header(name, "1 1 1", 3, "raw", "endian: little\n") + "\n01234567");
    auto in = brickconv::open_nrrd(brickconv::disk_files(), dir.file("t.nrrd"), {});
    ASSERT_TRUE(in.is_ok()) << name << ": " << in.status().message();
    EXPECT_EQ((*in)->describe().type, type) << name;
  }
}

TEST(ImporterNrrd, GzipAndTextEncodingsAttachedAndDetached) {
  TempDir dir;
  const auto values = test_values<std::int16_t>(7 * 5 * 3);
  const auto big = to_bytes(values, true);
  const std::string e = "endian: big\n";
  write_file(dir.file("g.nrrd"), concat({text_bytes(header("short", "7 5 3", 3, "gzip", e) + "\n"), gzip_bytes(big)}));
  std::filesystem::create_directories(dir.path() / "data");
  write_file(dir.file("data/g.raw.gz"), gzip_bytes(big));
  write_text(dir.file("g.nhdr"), header("short", "7 5 3", 3, "gz", e + "data file: data/g.raw.gz\n"));
  std::string text;
  for (std::size_t i = 0; i < values.size(); ++i)
    text += std::to_string(values[i]) + (i % 7 == 6 ? "\n" : i % 2 ? ", " : " ");
  write_text(dir.file("t.nrrd"), header("short", "7 5 3", 3, "ascii") + "\n" + text);
  write_text(dir.file("t.txt"), text);
  write_text(dir.file("t.nhdr"), header("short", "7 5 3", 3, "text", "datafile: t.txt\n"));
  write_file(dir.file("r.raw"), big);
  write_text(dir.file("r.nhdr"), header("short", "7 5 3", 3, "raw", e + "data file: " + dir.file("r.raw") + "\n"));
  for (const char* f : {"g.nrrd", "g.nhdr", "t.nrrd", "t.nhdr", "r.nhdr"}) {
    SCOPED_TRACE(f);
    expect_volume(opener(dir.file(f)), native_bytes(values));
  }
}

TEST(ImporterNrrd, ListAndPatternFileSets) {
  TempDir dir;
  const auto values = test_values<std::uint16_t>(7 * 5 * 3);
  const auto bytes = to_bytes(values, false);
  const std::size_t slice = 7 * 5 * 2;
  for (int z = 0; z < 3; ++z) {
    const auto part = std::span(bytes).subspan(z * slice, slice);
    // (Built by appending: GCC 12 warns falsely about "literal" + std::string.)
    auto name = [](std::string n, int i, const char* ext) { return n.append(std::to_string(i)).append(ext); };
    write_file(dir.file(name("s", z, ".raw")), part);
    write_file(dir.file(name("r", 2 - z, ".raw")), part);  // reversed numbering
    write_file(dir.file(name("z", z, ".gz")), gzip_bytes(part));
  }
  write_file(dir.file("whole.raw"), bytes);
  const std::string e = "endian: little\n";
  write_text(dir.file("list.nhdr"),
             header("ushort", "7 5 3", 3, "raw", e + "data file: LIST\ns0.raw\ns1.raw\ns2.raw\n"));
  write_text(dir.file("list3.nhdr"), header("ushort", "7 5 3", 3, "raw", e + "data file: LIST 3\nwhole.raw\n"));
  write_text(dir.file("pat.nhdr"), header("ushort", "7 5 3", 3, "raw", e + "data file: s%d.raw 0 2 1\n"));
  write_text(dir.file("rev.nhdr"), header("ushort", "7 5 3", 3, "raw", e + "data file: r%01d.raw 2 0 -1 2\n"));
  write_text(dir.file("gz.nhdr"), header("ushort", "7 5 3", 3, "gzip", e + "data file: z%d.gz 0 2 1\n"));
  for (const char* f : {"list.nhdr", "list3.nhdr", "pat.nhdr", "rev.nhdr", "gz.nhdr"}) {
    SCOPED_TRACE(f);
    expect_volume(opener(dir.file(f)), native_bytes(values));
  }
  write_text(dir.file("short.nhdr"), header("ushort", "7 5 3", 3, "raw", e + "data file: s%d.raw 0 1 1\n"));
  auto r = brickconv::open_nrrd(brickconv::disk_files(), dir.file("short.nhdr"), {});
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kCorrupt);
  write_text(dir.file("miss.nhdr"), header("ushort", "7 5 3", 3, "raw", e + "data file: s%d.raw 1 3 1\n"));
  r = brickconv::open_nrrd(brickconv::disk_files(), dir.file("miss.nhdr"), {});
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kIo);
  EXPECT_NE(r.status().message().find("s3.raw"), std::string::npos) << r.status().message();
  write_text(dir.file("fmt.nhdr"), header("ushort", "7 5 3", 3, "raw", e + "data file: s%s.raw 0 2 1\n"));
  r = brickconv::open_nrrd(brickconv::disk_files(), dir.file("fmt.nhdr"), {});
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kUnsupported);
}

TEST(ImporterNrrd, ByteSkipLineSkipAndDataAtEnd) {
  TempDir dir;
  const auto values = test_values<float>(7 * 5 * 3);
  const auto bytes = to_bytes(values, false);
  const std::string e = "endian: little\n";
  write_file(dir.file("skip.raw"), concat({text_bytes("0123456789"), bytes}));
  write_text(dir.file("bs.nhdr"), header("float", "7 5 3", 3, "raw", e + "byte skip: 10\ndata file: skip.raw\n"));
  write_file(dir.file("end.raw"), concat({text_bytes("unknown header length"), bytes}));
  write_text(dir.file("end.nhdr"), header("float", "7 5 3", 3, "raw", e + "byte skip: -1\ndata file: end.raw\n"));
  write_file(dir.file("lines.raw"), concat({text_bytes("line one\nline two\nXY"), bytes}));
  write_text(dir.file("ls.nhdr"),
             header("float", "7 5 3", 3, "raw", e + "line skip: 2\nbyte skip: 2\ndata file: lines.raw\n"));
  write_file(dir.file("skip.gz"), gzip_bytes(concat({text_bytes("0123456789"), bytes})));
  write_text(dir.file("gzs.nhdr"), header("float", "7 5 3", 3, "gzip", e + "byte skip: 10\ndata file: skip.gz\n"));
  for (const char* f : {"bs.nhdr", "end.nhdr", "ls.nhdr", "gzs.nhdr"}) {
    SCOPED_TRACE(f);
    expect_volume(opener(dir.file(f)), native_bytes(values));
  }
  write_text(dir.file("bad.nhdr"), header("float", "7 5 3", 3, "gzip", e + "byte skip: -1\ndata file: skip.gz\n"));
  auto r = brickconv::open_nrrd(brickconv::disk_files(), dir.file("bad.nhdr"), {});
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kCorrupt);
}

TEST(ImporterNrrd, GeometryAndMetadata) {
  TempDir dir;
  write_text(dir.file("g.nrrd"),
             header("uchar", "2 3 4", 3, "raw",
                    "space: left-posterior-superior\nspace directions: (0,2,0) (-3,0,0) (0,0,4)\n"
                    "space origin: (1.5,-2,3)\ncontent: phantom\npatient:=nobody\n#c\nunits:=HU\n") +
                 "\n" + std::string(24, 'x'));
  auto in = brickconv::open_nrrd(brickconv::disk_files(), dir.file("g.nrrd"), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const auto& d = (*in)->describe();
  EXPECT_EQ(d.spacing, (brickfmt::Vec3d{2, 3, 4}));
  EXPECT_EQ(d.origin, (brickfmt::Vec3d{1.5, -2, 3}));
  EXPECT_EQ(meta(d, "direction"), "0 1 0 -1 0 0 0 0 1");
  EXPECT_EQ(meta(d, "space"), "left-posterior-superior");
  EXPECT_EQ(meta(d, "nrrd.kv.patient"), "nobody");
  EXPECT_EQ(meta(d, "nrrd.kv.units"), "HU");
  EXPECT_EQ(meta(d, "nrrd.content"), "phantom");

  write_text(dir.file("s.nrrd"),
             header("uchar", "2 3 4", 3, "raw", "spacings: 0.5 0.25 nan\n") + "\n" + std::string(24, 'x'));
  in = brickconv::open_nrrd(brickconv::disk_files(), dir.file("s.nrrd"), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().spacing, (brickfmt::Vec3d{0.5, 0.25, 1}));
  brickconv::ImportOptions o;
  o.spacing = brickfmt::Vec3d{1, 2, 3};
  in = brickconv::open_nrrd(brickconv::disk_files(), dir.file("s.nrrd"), o);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().spacing, (brickfmt::Vec3d{1, 2, 3}));
  o = {};
  o.dims = brickfmt::Vec3u{2, 3, 5};
  EXPECT_EQ(brickconv::open_nrrd(brickconv::disk_files(), dir.file("s.nrrd"), o).status().code(),
            ErrorCode::kInvalidArgument);
}

TEST(ImporterNrrd, TwoDimensionalImagesAndRgb) {
  TempDir dir;
  const auto gray = native_bytes(test_values<std::uint8_t>(7 * 5));
  write_file(dir.file("g.nrrd"), concat({text_bytes(header("uchar", "7 5", 2, "raw") + "\n"), gray}));
  auto in = brickconv::open_nrrd(brickconv::disk_files(), dir.file("g.nrrd"), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().dims, (brickfmt::Vec3u{7, 5, 1}));
  expect_volume(opener(dir.file("g.nrrd")), gray);
  const auto rgb = native_bytes(test_values<std::uint8_t>(3 * 7 * 5));
  write_file(dir.file("c.nrrd"),
             concat({text_bytes(header("uchar", "3 7 5", 3, "raw", "kinds: RGB-color space space\n") + "\n"), rgb}));
  in = brickconv::open_nrrd(brickconv::disk_files(), dir.file("c.nrrd"), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().dims, (brickfmt::Vec3u{7, 5, 1}));
  EXPECT_EQ((*in)->describe().components, 3u);
  expect_volume(opener(dir.file("c.nrrd")), rgb);
}

// A gzip stream of 30 bytes with its deflate data or its CRC damaged.
std::string damaged_gzip(bool crc = false) {
  std::string z = as_text(gzip_bytes(test_values<std::byte>(30)));
  z[crc ? z.size() - 6 : 12] ^= 0x5a;
  return z;
}

TEST(ImporterNrrd, MalformedInputsAreErrors) {
  TempDir dir;
  const std::string e = "endian: little\n";
  struct Case {
    const char* name;
    std::string text;
    ErrorCode code;
    const char* needle;
  };
  const Case cases[] = {
      {"garbage", "\x89PNG\r\n\x1a\n not a nrrd at all", ErrorCode::kCorrupt, "NRRD000"},
      {"fields", "NRRD0004\ntype: short\n\n", ErrorCode::kCorrupt, "dimension"},
      {"sizes", header("uchar", "7 5", 3, "raw") + "\n", ErrorCode::kCorrupt, "sizes"},
      {"zero", header("uchar", "7 0 3", 3, "raw") + "\n", ErrorCode::kCorrupt, "7x0x3"},
      {"overflow", header("uchar", "2147483648 2147483648 2147483648", 3, "raw") + "\n", ErrorCode::kCorrupt, "limit"},
      {"huge", header("uchar", "9999999999999 1 1", 3, "raw") + "\n", ErrorCode::kCorrupt, "extent"},
      {"short", header("short", "7 5 3", 3, "raw", e) + "\n" + std::string(200, 'x'), ErrorCode::kCorrupt, "210"},
      {"endian", header("short", "1 1 1", 3, "raw") + "\nxx", ErrorCode::kCorrupt, "endian"},
      {"bzip2", header("uchar", "1 1 1", 3, "bzip2") + "\nx", ErrorCode::kUnsupported, "bzip2"},
      {"enc", header("uchar", "1 1 1", 3, "zip") + "\nx", ErrorCode::kCorrupt, "zip"},
      {"type", header("quad", "1 1 1", 3, "raw") + "\nx", ErrorCode::kCorrupt, "type"},
      {"5d", header("uchar", "1 1 1 1 2", 5, "raw") + "\nxx", ErrorCode::kUnsupported, "5-D"},
      {"4d", header("uchar", "5 2 2 2", 4, "raw") + "\n" + std::string(40, 'x'), ErrorCode::kUnsupported, "component"},
      {"line", "NRRD0004\ntype uchar\n\n", ErrorCode::kCorrupt, "line 2"},
      {"nofile", header("uchar", "1 1 1", 3, "raw", "data file: nowhere.raw\n"), ErrorCode::kIo, "nowhere.raw"},
      {"text", header("uchar", "3 1 1", 3, "text") + "\n1 2 x3\n", ErrorCode::kCorrupt, "x3"},
      {"textrange", header("uchar", "3 1 1", 3, "text") + "\n1 2 256\n", ErrorCode::kCorrupt, "256"},
      {"textshort", header("uchar", "3 1 1", 3, "text") + "\n1 2\n", ErrorCode::kCorrupt, "2 values"},
      {"gzshort", header("uchar", "30 1 1", 3, "gzip") + "\n" + as_text(gzip_bytes(text_bytes(std::string(20, 'a')))),
       ErrorCode::kCorrupt, "20 decoded bytes"},
      {"gzbad", header("uchar", "30 1 1", 3, "gzip") + "\n" + damaged_gzip(), ErrorCode::kCorrupt, "inflate"},
      {"gztail", header("uchar", "30 1 1", 3, "gzip") + "\n" + damaged_gzip(true), ErrorCode::kCorrupt, "inflate"},
      {"list", header("uchar", "1 1 2", 3, "raw", "data file: LIST\n"), ErrorCode::kCorrupt, "no files"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.file(std::string(c.name) + ".nrrd");
    write_text(path, c.text);
    auto in = brickconv::open_nrrd(brickconv::disk_files(), path, {});
    brickfmt::Status s = in.is_ok() ? read_volume(**in, 1).status() : in.status();
    ASSERT_FALSE(s.is_ok());
    EXPECT_EQ(s.code(), c.code) << s.message();
    EXPECT_NE(s.message().find(c.needle), std::string::npos) << s.message();
  }
}

// Files written by teem's own unu (Debian package teem-apps: "teem-unu" or "unu").
TEST(ImporterNrrd, ReadsFilesWrittenByUnu) {
  const auto unu = find_tool({"teem-unu", "unu"});
  if (!unu) GTEST_SKIP() << "unu not on PATH (apt-get install teem-apps)";
  TempDir dir;
  const auto values = test_values<std::int16_t>(7 * 5 * 3);
  write_file(dir.file("in.raw"), to_bytes(values, false));
  const std::string q = "'";
  ASSERT_EQ(run_command(*unu + " make -i " + q + dir.file("in.raw") + q +
                        " -t short -s 7 5 3 -sp 0.5 0.75 2 -e raw -en little -o " + q + dir.file("base.nrrd") + q),
            0);
  struct Save {
    const char* name;
    const char* args;
  };
  for (const Save& s : {Save{"raw_big.nrrd", "-e raw -en big"}, Save{"gz_big.nrrd", "-e gzip -en big"},
                        Save{"gz_little.nrrd", "-e gzip -en little"}, Save{"ascii.nrrd", "-e ascii"},
                        Save{"detached.nhdr", "-e gzip -en big"}}) {
    SCOPED_TRACE(s.name);
    ASSERT_EQ(run_command(*unu + " save -f nrrd " + s.args + " -i " + q + dir.file("base.nrrd") + q + " -o " + q +
                          dir.file(s.name) + q),
              0);
    expect_volume(opener(dir.file(s.name)), native_bytes(values));
    auto in = brickconv::open_nrrd(brickconv::disk_files(), dir.file(s.name), {});
    ASSERT_TRUE(in.is_ok());
    EXPECT_EQ((*in)->describe().spacing, (brickfmt::Vec3d{0.5, 0.75, 2}));
  }
  // A 3-vector first axis with space directions, written as a detached header.
  const auto vec = test_values<float>(3 * 7 * 5 * 3);
  write_file(dir.file("vec.raw"), to_bytes(vec, false));
  ASSERT_EQ(run_command(*unu + " make -h -i " + q + dir.file("vec.raw") + q +
                        " -t float -s 3 7 5 3 -k 3-vector space space space -spc RAS"
                        " -dirs \"none (1,0,0) (0,2,0) (0,0,3)\" -orig \"(4,5,6)\" -e raw -en little -o " +
                        q + dir.file("vec.nhdr") + q),
            0);
  expect_volume(opener(dir.file("vec.nhdr")), native_bytes(vec));
  auto in = brickconv::open_nrrd(brickconv::disk_files(), dir.file("vec.nhdr"), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().components, 3u);
  EXPECT_EQ((*in)->describe().spacing, (brickfmt::Vec3d{1, 2, 3}));
  EXPECT_EQ((*in)->describe().origin, (brickfmt::Vec3d{4, 5, 6}));
}

}  // namespace
