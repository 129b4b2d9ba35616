// The HDF5 importer: datasets written here with the HDF5 library, contiguous,
// compact, chunked, deflated and shuffled, every integer and float type in both
// byte orders, nested group paths, the spacing attributes, chunk-aligned
// reading, and the errors; truncated and garbled files; and files made by
// h5import and h5repack, compared value for value with what h5dump reads.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <functional>

#include "fixtures_util.hpp"
#include "importers/importer_common.hpp"
#include "importers/importers.hpp"
#include "sci_fixtures.hpp"

namespace {

using brickfmt::ErrorCode;
using brickfmt::VoxelType;
using namespace brickfmt_test;

constexpr hsize_t kNx = 9, kNy = 6, kNz = 5;

brickconv::OpenResult open_h5(const std::string& path, brickconv::ImportOptions o = {}) {
  return brickconv::open_hdf5(brickconv::disk_files(), path, o);
}

struct DatasetSpec {
  std::string path = "/vol";
  hid_t file_type = H5T_STD_I16LE;
  hid_t mem_type = H5T_NATIVE_INT16;
  std::array<hsize_t, 3> dims{kNz, kNy, kNx};
  std::vector<hsize_t> chunks;  // empty: contiguous
  int deflate = -1;             // -1: none
  bool shuffle = false;
  bool compact = false;
};

// Groups on the way to spec.path are created as needed.
void write_dataset(hid_t file, const DatasetSpec& s, const void* data) {
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (!s.chunks.empty()) H5Pset_chunk(dcpl, static_cast<int>(s.chunks.size()), s.chunks.data());
  if (s.shuffle) H5Pset_shuffle(dcpl);
  if (s.deflate >= 0) H5Pset_deflate(dcpl, static_cast<unsigned>(s.deflate));
  if (s.compact) H5Pset_layout(dcpl, H5D_COMPACT);
  hid_t space = H5Screate_simple(3, s.dims.data(), nullptr);
  hid_t d = H5Dcreate2(file, s.path.c_str(), s.file_type, space, lcpl, dcpl, H5P_DEFAULT);
  ASSERT_GE(d, 0) << s.path;
  ASSERT_GE(H5Dwrite(d, s.mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), 0);
  H5Dclose(d);
  H5Sclose(space);
  H5Pclose(dcpl);
  H5Pclose(lcpl);
}

template <class T>
void write_file_with(const std::string& path, const DatasetSpec& s, const std::vector<T>& values) {
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  write_dataset(f, s, values.data());
  H5Fclose(f);
}

void put_attribute(hid_t file, const std::string& object, const char* name, const std::vector<double>& v) {
  hid_t obj = H5Oopen(file, object.c_str(), H5P_DEFAULT);
  const hsize_t n = v.size();
  hid_t space = H5Screate_simple(1, &n, nullptr);
  hid_t a = H5Acreate2(obj, name, H5T_IEEE_F32BE, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, v.data());
  H5Aclose(a);
  H5Sclose(space);
  H5Oclose(obj);
}

TEST(ImporterHdf5, ContiguousCompactChunkedAndFiltered) {
  TempDir dir;
  const auto values = test_values<std::int16_t>(kNx * kNy * kNz);
  struct Case {
    const char* name;
    std::vector<hsize_t> chunks;
    int deflate;
    bool shuffle, compact;
    const char* layout;
    const char* filters;
  };
  const std::vector<Case> cases{
      {"contiguous", {}, -1, false, false, "contiguous", ""},
      {"compact", {}, -1, false, true, "compact", ""},
      {"chunked", {2, 4, 4}, -1, false, false, "chunked", ""},
      {"deflate", {2, 4, 4}, 6, false, false, "chunked", "deflate(6)"},
      {"shuffle+deflate", {3, 6, 9}, 9, true, false, "chunked", "shuffle, deflate(9)"},
      {"one chunk", {5, 6, 9}, 1, false, false, "chunked", "deflate(1)"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    DatasetSpec s;
    s.chunks = c.chunks;
    s.deflate = c.deflate;
    s.shuffle = c.shuffle;
    s.compact = c.compact;
    const std::string path = dir.file(std::string(c.name) + ".h5");
    write_file_with(path, s, values);
    auto in = open_h5(path);
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    const auto& d = (*in)->describe();
    EXPECT_EQ(d.dims, (brickfmt::Vec3u{kNx, kNy, kNz}));
    EXPECT_EQ(d.type, VoxelType::kI16);
    EXPECT_EQ(meta(d, "source_format"), "hdf5");
    EXPECT_EQ(meta(d, "hdf5.dataset"), "/vol");
    EXPECT_EQ(meta(d, "hdf5.layout"), c.layout);
    if (*c.filters) {
      EXPECT_EQ(meta(d, "hdf5.filters"), c.filters);
    }
    EXPECT_EQ((*in)->format_name(), "hdf5");
    expect_volume([&] { return open_h5(path); }, native_bytes(values));
  }
}

template <class T>
void check_type(const std::string& path, hid_t file_type, hid_t mem_type, VoxelType expected, const char* order) {
  SCOPED_TRACE(path);
  const auto values = test_values<T>(kNx * kNy * kNz, static_cast<unsigned>(sizeof(T)));
  DatasetSpec s;
  s.file_type = file_type;
  s.mem_type = mem_type;
  s.chunks = {2, 3, 9};
  s.deflate = 4;
  write_file_with(path, s, values);
  auto in = open_h5(path);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().type, expected);
  if (sizeof(T) > 1) {
    EXPECT_EQ(meta((*in)->describe(), "original_byte_order"), order);
  }
  expect_volume([&] { return open_h5(path); }, native_bytes(values));
}

TEST(ImporterHdf5, EveryTypeInBothByteOrders) {
  TempDir dir;
  check_type<std::int8_t>(dir.file("i8.h5"), H5T_STD_I8BE, H5T_NATIVE_INT8, VoxelType::kI8, "big");
  check_type<std::uint8_t>(dir.file("u8.h5"), H5T_STD_U8LE, H5T_NATIVE_UINT8, VoxelType::kU8, "little");
  for (bool be : {false, true}) {
    const char* o = be ? "big" : "little";
    const std::string p = be ? "be_" : "le_";
    check_type<std::int16_t>(dir.file(p + "i16.h5"), be ? H5T_STD_I16BE : H5T_STD_I16LE, H5T_NATIVE_INT16,
                             VoxelType::kI16, o);
    check_type<std::uint16_t>(dir.file(p + "u16.h5"), be ? H5T_STD_U16BE : H5T_STD_U16LE, H5T_NATIVE_UINT16,
                              VoxelType::kU16, o);
    check_type<std::int32_t>(dir.file(p + "i32.h5"), be ? H5T_STD_I32BE : H5T_STD_I32LE, H5T_NATIVE_INT32,
                             VoxelType::kI32, o);
    check_type<std::uint32_t>(dir.file(p + "u32.h5"), be ? H5T_STD_U32BE : H5T_STD_U32LE, H5T_NATIVE_UINT32,
                              VoxelType::kU32, o);
    check_type<std::int64_t>(dir.file(p + "i64.h5"), be ? H5T_STD_I64BE : H5T_STD_I64LE, H5T_NATIVE_INT64,
                             VoxelType::kI64, o);
    check_type<std::uint64_t>(dir.file(p + "u64.h5"), be ? H5T_STD_U64BE : H5T_STD_U64LE, H5T_NATIVE_UINT64,
                              VoxelType::kU64, o);
    check_type<float>(dir.file(p + "f32.h5"), be ? H5T_IEEE_F32BE : H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, VoxelType::kF32,
                      o);
    check_type<double>(dir.file(p + "f64.h5"), be ? H5T_IEEE_F64BE : H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, VoxelType::kF64,
                       o);
  }
}

TEST(ImporterHdf5, NestedGroupsAndDatasetChoice) {
  TempDir dir;
  const std::string path = dir.file("nested.h5");
  const auto a = test_values<std::uint16_t>(kNx * kNy * kNz, 1);
  const auto b = test_values<std::uint16_t>(kNx * kNy * kNz, 2);
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  DatasetSpec s;
  s.file_type = H5T_STD_U16BE;
  s.mem_type = H5T_NATIVE_UINT16;
  s.path = "/exp/run1/raw/volume";
  write_dataset(f, s, a.data());
  s.path = "/exp/run2/volume";
  write_dataset(f, s, b.data());
  const std::vector<float> flat(6, 1.0f);  // a 2-D dataset is no candidate
  DatasetSpec flat_spec;
  flat_spec.path = "/exp/mask";
  hsize_t d2[2] = {2, 3};
  hid_t sp = H5Screate_simple(2, d2, nullptr);
  hid_t ds = H5Dcreate2(f, "/exp/mask", H5T_IEEE_F32LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, flat.data());
  H5Dclose(ds);
  H5Sclose(sp);
  H5Fclose(f);

  auto several = open_h5(path);
  ASSERT_FALSE(several.is_ok());
  EXPECT_EQ(several.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(several.status().message().find("/exp/run1/raw/volume (5x6x9 uint16 big-endian)"), std::string::npos)
      << several.status().message();
  EXPECT_NE(several.status().message().find("/exp/run2/volume"), std::string::npos);
  EXPECT_NE(several.status().message().find("--dataset"), std::string::npos);
  for (const char* p : {"/exp/run1/raw/volume", "exp/run1/raw/volume"}) {
    brickconv::ImportOptions o;
    o.dataset = p;
    expect_volume([&] { return open_h5(path, o); }, native_bytes(a));
  }
  brickconv::ImportOptions o;
  o.dataset = "/exp/run2/volume";
  expect_volume([&] { return open_h5(path, o); }, native_bytes(b));

  struct Bad {
    std::string dataset;
    std::string needle;
  };
  for (const Bad& bad : {Bad{"/exp/run3/volume", "no dataset '/exp/run3/volume' (datasets: /exp/mask (2x3 float32"},
                         Bad{"/exp/run1", "'/exp/run1' is a group, not a dataset"},
                         Bad{"/exp/mask", "has 2 dimensions (2x3); a volume needs 3"}}) {
    brickconv::ImportOptions bo;
    bo.dataset = bad.dataset;
    auto r = open_h5(path, bo);
    ASSERT_FALSE(r.is_ok()) << bad.dataset;
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(r.status().message().find(bad.needle), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find(path), std::string::npos) << r.status().message();
  }
}

TEST(ImporterHdf5, SpacingFromAttributes) {
  TempDir dir;
  const auto values = test_values<float>(kNx * kNy * kNz);
  struct Case {
    const char* attr;
    const char* on;  // object carrying the attribute
    std::vector<double> v;
    brickfmt::Vec3d expect;
    const char* units;
  };
  const std::vector<Case> cases{
      {"element_size_um", "/g/vol", {2.0, 0.5, 0.25}, {0.25, 0.5, 2.0}, "um"},
      {"spacing", "/g/vol", {1.5}, {1.5, 1.5, 1.5}, nullptr},
      {"resolution", "/g", {3, 2, 1}, {1, 2, 3}, nullptr},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.attr);
    const std::string path = dir.file(std::string(c.attr) + ".h5");
    hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    DatasetSpec s;
    s.path = "/g/vol";
    s.file_type = H5T_IEEE_F32LE;
    s.mem_type = H5T_NATIVE_FLOAT;
    write_dataset(f, s, values.data());
    put_attribute(f, c.on, c.attr, c.v);
    H5Fclose(f);
    auto in = open_h5(path);
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    EXPECT_EQ((*in)->describe().spacing, c.expect);
    EXPECT_NE(meta((*in)->describe(), "spacing_source").find(c.attr), std::string::npos);
    if (c.units) {
      EXPECT_EQ(meta((*in)->describe(), "spatial_units"), c.units);
    }
    brickconv::ImportOptions o;
    o.spacing = brickfmt::Vec3d{4, 5, 6};
    auto over = open_h5(path, o);
    ASSERT_TRUE(over.is_ok());
    EXPECT_EQ((*over)->describe().spacing, (brickfmt::Vec3d{4, 5, 6}));
    EXPECT_EQ(meta((*over)->describe(), "header_spacing"), brickconv::detail::format_doubles(c.expect));
  }
}

TEST(ImporterHdf5, ChunksAreReadWholeWhateverTheSlabs) {
  // 37 slices in chunks 8 deep (the last one partial), deflated: any slab
  // sequence gives the same voxels.
  TempDir dir;
  const std::string path = dir.file("deep.h5");
  DatasetSpec s;
  s.dims = {37, 11, 13};
  s.chunks = {8, 5, 7};
  s.deflate = 3;
  s.file_type = H5T_STD_U32BE;
  s.mem_type = H5T_NATIVE_UINT32;
  const auto values = test_values<std::uint32_t>(37 * 11 * 13);
  write_file_with(path, s, values);
  expect_volume([&] { return open_h5(path); }, native_bytes(values));
  auto in = open_h5(path);
  ASSERT_TRUE(in.is_ok());
  EXPECT_EQ(meta((*in)->describe(), "hdf5.chunks"), "8 5 7");
  for (std::uint64_t slab : {3u, 5u, 8u, 13u}) {
    auto src = open_h5(path);
    auto got = read_volume(**src, slab);
    ASSERT_TRUE(got.is_ok());
    EXPECT_TRUE(*got == native_bytes(values)) << "slabs of " << slab;
  }
}

TEST(ImporterHdf5, ErrorsNameTheFileAndTheProblem) {
  TempDir dir;
  struct Case {
    std::string path;
    brickconv::ImportOptions options;
    ErrorCode code;
    std::string needle;
  };
  std::vector<Case> cases;
  cases.push_back({dir.file("missing.h5"), {}, ErrorCode::kIo, "missing.h5"});
  write_text(dir.file("text.h5"), std::string(3000, 'x'));
  cases.push_back({dir.file("text.h5"), {}, ErrorCode::kCorrupt, "not a readable HDF5 file"});
  {  // nothing 3-D: a compound dataset
    const std::string p = dir.file("compound.h5");
    hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hid_t t = H5Tcreate(H5T_COMPOUND, 8);
    H5Tinsert(t, "a", 0, H5T_NATIVE_INT);
    H5Tinsert(t, "b", 4, H5T_NATIVE_FLOAT);
    hsize_t d[3] = {2, 2, 2};
    hid_t sp = H5Screate_simple(3, d, nullptr);
    hid_t ds = H5Dcreate2(f, "/rec", t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(ds);
    H5Sclose(sp);
    H5Tclose(t);
    H5Fclose(f);
    cases.push_back(
        {p, {}, ErrorCode::kUnsupported, "no 3-D integer or float dataset (datasets: /rec (2x2x2 compound))"});
    brickconv::ImportOptions o;
    o.dataset = "/rec";
    cases.push_back({p, o, ErrorCode::kUnsupported, "type compound"});
    o = {};
    o.variable = "rec";
    cases.push_back({p, o, ErrorCode::kInvalidArgument, "--variable applies to netcdf input"});
    o = {};
    o.dims = brickfmt::Vec3u{1, 2, 3};
    o.dataset = "/none";
    cases.push_back({p, o, ErrorCode::kInvalidArgument, "no dataset '/none'"});
  }
  {  // --dims contradicting the dataset
    const std::string p = dir.file("ok.h5");
    write_file_with(p, DatasetSpec{}, test_values<std::int16_t>(kNx * kNy * kNz));
    brickconv::ImportOptions o;
    o.dims = brickfmt::Vec3u{1, 2, 3};
    cases.push_back({p, o, ErrorCode::kInvalidArgument, "--dims 1x2x3 contradicts"});
  }
  for (const auto& c : cases) {
    SCOPED_TRACE(c.path);
    auto r = brickconv::open_volume(c.path, "hdf5", c.options);  // the registry refuses what HDF5 does not take
    ASSERT_FALSE(r.is_ok());
    EXPECT_EQ(r.status().code(), c.code) << r.status().message();
    EXPECT_NE(r.status().message().find(c.needle), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find(c.path), std::string::npos) << r.status().message();
  }
}

TEST(ImporterHdf5, DetectedByTheRegistry) {
  TempDir dir;
  write_file_with(dir.file("data.bin"), DatasetSpec{}, test_values<std::int16_t>(kNx * kNy * kNz));
  write_file_with(dir.file("data.h5"), DatasetSpec{}, test_values<std::int16_t>(kNx * kNy * kNz));
  for (const char* f : {"data.bin", "data.h5"}) {
    auto in = brickconv::open_volume(dir.file(f), "", {});
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    EXPECT_EQ((*in)->format_name(), "hdf5");
  }
}

TEST(ImporterHdf5, TruncatedAndGarbledFilesGiveErrors) {
  TempDir dir;
  for (bool chunked : {false, true}) {
    SCOPED_TRACE(chunked ? "chunked" : "contiguous");
    DatasetSpec s;
    s.path = "/g/vol";
    if (chunked) {
      s.chunks = {2, 3, 4};
      s.deflate = 6;
    }
    const std::string good = dir.file("good.h5");
    const auto values = test_values<std::int32_t>(kNx * kNy * kNz);
    write_file_with(good, s, values);
    const auto bytes = read_file_bytes(good);
    for (std::size_t cut = 0; cut < bytes.size(); cut += 97) {
      write_file(dir.file("cut.h5"), std::span(bytes).first(cut));
      auto r = brickconv::open_hdf5(brickconv::disk_files(), dir.file("cut.h5"), {});
      if (r.is_ok()) {
        auto all = read_volume(**r, 1);
        EXPECT_FALSE(all.is_ok()) << "truncated to " << cut << " of " << bytes.size() << " bytes read without error";
      }
    }
    fuzz_file(
        bytes, dir.file("bad.h5"), 150, [](const std::string& p) { return open_h5(p); }, native_bytes(values));
  }
}

// --- files made by the HDF5 tools ---------------------------------------------------

TEST(ImporterHdf5, FilesFromH5importMatchH5dumpValueForValue) {
  const auto h5import = find_tool({"h5import"});
  const auto h5dump = find_tool({"h5dump"});
  const auto h5repack = find_tool({"h5repack"});
  if (!h5import || !h5dump) GTEST_SKIP() << "h5import/h5dump not installed (apt-get install hdf5-tools)";
  TempDir dir;
  // int16 big-endian, chunked and deflated; float64 big-endian, contiguous.
  std::string ints, floats;
  for (int i = 0; i < 3 * 4 * 5; ++i) {
    ints += std::to_string(i * 1103 - 32000) + (i % 5 == 4 ? "\n" : " ");
    floats += std::to_string(i * 0.125 - 3.5) + "e" + std::to_string(i % 7 - 3) + (i % 5 == 4 ? "\n" : " ");
  }
  write_text(dir.file("ints.txt"), ints);
  write_text(dir.file("floats.txt"), floats);
  write_text(dir.file("ints.cfg"),
             "PATH grp/sub/ints\nINPUT-CLASS TEXTIN\nINPUT-SIZE 32\nRANK 3\nDIMENSION-SIZES 3 4 5\n"
             "OUTPUT-CLASS IN\nOUTPUT-SIZE 16\nOUTPUT-ARCHITECTURE STD\nOUTPUT-BYTE-ORDER BE\n"
             "CHUNKED-DIMENSION-SIZES 2 3 5\nCOMPRESSION-TYPE GZIP\nCOMPRESSION-PARAM 6\n");
  write_text(dir.file("floats.cfg"),
             "PATH grp/floats\nINPUT-CLASS TEXTFP\nINPUT-SIZE 64\nRANK 3\nDIMENSION-SIZES 3 4 5\n"
             "OUTPUT-CLASS FP\nOUTPUT-SIZE 64\nOUTPUT-ARCHITECTURE IEEE\nOUTPUT-BYTE-ORDER BE\n");
  const std::string h5 = dir.file("tools.h5");
  ASSERT_EQ(run_command(*h5import + " " + dir.file("ints.txt") + " -c " + dir.file("ints.cfg") + " " +
                        dir.file("floats.txt") + " -c " + dir.file("floats.cfg") + " -o " + h5),
            0);
  std::vector<std::string> files{h5};
  if (h5repack) {  // the same datasets re-chunked and recompressed by h5repack
    const std::string re = dir.file("repacked.h5");
    ASSERT_EQ(run_command(*h5repack + " -l CHUNK=1x4x2 -f SHUF -f GZIP=9 " + h5 + " " + re), 0);
    files.push_back(re);
  }
  for (const auto& f : files) {
    for (const auto& [ds, type] : {std::pair<std::string, VoxelType>{"/grp/sub/ints", VoxelType::kI16},
                                   std::pair<std::string, VoxelType>{"/grp/floats", VoxelType::kF64}}) {
      SCOPED_TRACE(f + " " + ds);
      const std::string ref_path = f + "." + std::to_string(static_cast<int>(type)) + ".bin";
      ASSERT_EQ(run_command(*h5dump + " -d " + ds + " -b LE -o " + ref_path + " " + f), 0);
      const auto ref = read_file_bytes(ref_path);
      brickconv::ImportOptions o;
      o.dataset = ds;
      auto in = open_h5(f, o);
      ASSERT_TRUE(in.is_ok()) << in.status().message();
      EXPECT_EQ((*in)->describe().type, type);
      EXPECT_EQ((*in)->describe().dims, (brickfmt::Vec3u{5, 4, 3}));
      EXPECT_EQ(meta((*in)->describe(), "original_byte_order"), "big");
      const auto level0 = level0_via_brick(**in, f + ".brick");
      ASSERT_EQ(level0.size(), ref.size());
      if (type == VoxelType::kI16) {
        EXPECT_EQ(values_of<std::int16_t>(level0), values_of<std::int16_t>(ref));
      } else {
        EXPECT_EQ(values_of<double>(level0), values_of<double>(ref));
      }
    }
  }
}

}  // namespace
