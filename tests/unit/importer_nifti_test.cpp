// The NIfTI importer: NIfTI-1 and -2 headers in both byte orders, .nii,
// .nii.gz and .hdr/.img, every supported datatype, RGB, planar vector
// components interleaved on read, geometry and rescale metadata, malformed
// headers; and, when nibabel is installed, files it wrote.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "fixtures_util.hpp"
#include "importers/importers.hpp"

namespace {

using brickfmt::ErrorCode;
using brickfmt::VoxelType;
using namespace brickfmt_test;

struct NiftiSpec {
  int version = 1;
  bool big = false;
  std::array<std::int64_t, 8> dim{3, 7, 5, 3, 1, 1, 1, 1};
  int datatype = 2;
  std::array<double, 8> pixdim{1, 1, 1, 1, 0, 0, 0, 0};
  double vox_offset = -1;  // -1: just past the header and its 4 extension bytes
  double slope = 0, inter = 0;
  int qform_code = 0, sform_code = 0, xyzt_units = 0;
  std::array<double, 6> quatern{};
  std::array<std::array<double, 4>, 3> srow{};
  std::string magic;  // "" = the single-file magic
};

template <class T>
void put(std::vector<std::byte>& b, std::size_t off, T v, bool big) {
  const auto bytes = to_bytes(std::vector<T>{v}, big);
  std::copy(bytes.begin(), bytes.end(), b.begin() + static_cast<std::ptrdiff_t>(off));
}

// The header plus its extension flag, padded to vox_offset.
std::vector<std::byte> nifti_header(const NiftiSpec& s) {
  const bool v1 = s.version == 1;
  const std::size_t size = v1 ? 348 : 540;
  const double offset = s.vox_offset < 0 ? static_cast<double>(size + 4) : s.vox_offset;
  std::vector<std::byte> b(std::max<std::size_t>(size + 4, static_cast<std::size_t>(offset)));
  put<std::int32_t>(b, 0, static_cast<std::int32_t>(size), s.big);
  if (v1) {
    const std::string magic = s.magic.empty() ? std::string("n+1\0", 4) : s.magic;
    std::memcpy(&b[344], magic.data(), std::min<std::size_t>(magic.size(), 4));
    for (int i = 0; i < 8; ++i) put<std::int16_t>(b, 40 + 2 * i, static_cast<std::int16_t>(s.dim[i]), s.big);
    put<std::int16_t>(b, 70, static_cast<std::int16_t>(s.datatype), s.big);
    for (int i = 0; i < 8; ++i) put<float>(b, 76 + 4 * i, static_cast<float>(s.pixdim[i]), s.big);
    put<float>(b, 108, static_cast<float>(offset), s.big);
    put<float>(b, 112, static_cast<float>(s.slope), s.big);
    put<float>(b, 116, static_cast<float>(s.inter), s.big);
    b[123] = static_cast<std::byte>(s.xyzt_units);
    put<std::int16_t>(b, 252, static_cast<std::int16_t>(s.qform_code), s.big);
    put<std::int16_t>(b, 254, static_cast<std::int16_t>(s.sform_code), s.big);
    for (int i = 0; i < 6; ++i) put<float>(b, 256 + 4 * i, static_cast<float>(s.quatern[i]), s.big);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) put<float>(b, 280 + 16 * r + 4 * c, static_cast<float>(s.srow[r][c]), s.big);
    }
  } else {
    const std::string magic = s.magic.empty() ? std::string("n+2\0\r\n\032\n", 8) : s.magic;
    std::memcpy(&b[4], magic.data(), std::min<std::size_t>(magic.size(), 8));
    put<std::int16_t>(b, 12, static_cast<std::int16_t>(s.datatype), s.big);
    for (int i = 0; i < 8; ++i) put<std::int64_t>(b, 16 + 8 * i, s.dim[i], s.big);
    for (int i = 0; i < 8; ++i) put<double>(b, 104 + 8 * i, s.pixdim[i], s.big);
    put<std::int64_t>(b, 168, static_cast<std::int64_t>(offset), s.big);
    put<double>(b, 176, s.slope, s.big);
    put<double>(b, 184, s.inter, s.big);
    put<std::int32_t>(b, 344, s.qform_code, s.big);
    put<std::int32_t>(b, 348, s.sform_code, s.big);
    for (int i = 0; i < 6; ++i) put<double>(b, 352 + 8 * i, s.quatern[i], s.big);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) put<double>(b, 400 + 32 * r + 8 * c, s.srow[r][c], s.big);
    }
    put<std::int32_t>(b, 500, s.xyzt_units, s.big);
  }
  return b;
}

auto opener(const std::string& path) {
  return [path] { return brickconv::open_nifti(brickconv::disk_files(), path, {}); };
}

template <class T>
void check_type(int datatype, VoxelType type) {
  for (int version : {1, 2}) {
    for (bool big : {false, true}) {
      for (bool gz : {false, true}) {
        SCOPED_TRACE("NIfTI-" + std::to_string(version) + " datatype " + std::to_string(datatype) +
                     (big ? " big" : " little") + (gz ? " gz" : ""));
        TempDir dir;
        NiftiSpec s{.version = version, .big = big, .datatype = datatype};
        const auto values = test_values<T>(7 * 5 * 3);
        auto file = concat({nifti_header(s), to_bytes(values, big)});
        const std::string path = dir.file(gz ? "v.nii.gz" : "v.nii");
        write_file(path, gz ? gzip_bytes(file) : file);
        expect_volume(opener(path), native_bytes(values));
        auto in = brickconv::open_nifti(brickconv::disk_files(), path, {});
        ASSERT_TRUE(in.is_ok()) << in.status().message();
        EXPECT_EQ((*in)->describe().type, type);
        EXPECT_EQ((*in)->describe().dims, (brickfmt::Vec3u{7, 5, 3}));
        EXPECT_EQ(meta((*in)->describe(), "nifti.version"), std::to_string(version));
        if (sizeof(T) > 1) {
          EXPECT_EQ(meta((*in)->describe(), "original_byte_order"), big ? "big" : "little");
        }
      }
    }
  }
}

TEST(ImporterNifti, RoundTripsDatatypesEndiansVersionsAndGzip) {
  check_type<std::uint8_t>(2, VoxelType::kU8);
  check_type<std::int16_t>(4, VoxelType::kI16);
  check_type<std::int32_t>(8, VoxelType::kI32);
  check_type<float>(16, VoxelType::kF32);
  check_type<double>(64, VoxelType::kF64);
  check_type<std::int8_t>(256, VoxelType::kI8);
  check_type<std::uint16_t>(512, VoxelType::kU16);
  check_type<std::uint32_t>(768, VoxelType::kU32);
  check_type<std::int64_t>(1024, VoxelType::kI64);
  check_type<std::uint64_t>(1280, VoxelType::kU64);
}

TEST(ImporterNifti, RgbAndRgbaAreInterleavedComponents) {
  TempDir dir;
  for (auto [code, comps] : {std::pair{128, 3u}, std::pair{2304, 4u}}) {
    const auto values = test_values<std::uint8_t>(7 * 5 * 3 * comps);
    write_file(dir.file("c.nii"), concat({nifti_header({.datatype = code}), to_bytes(values, false)}));
    expect_volume(opener(dir.file("c.nii")), native_bytes(values));
    auto in = brickconv::open_nifti(brickconv::disk_files(), dir.file("c.nii"), {});
    ASSERT_TRUE(in.is_ok());
    EXPECT_EQ((*in)->describe().components, comps);
  }
}

// dim[5] components are stored one whole volume after another; read_slab interleaves.
TEST(ImporterNifti, VectorComponentsAreInterleavedOnRead) {
  const std::size_t n = 7 * 5 * 3;
  const auto planar = test_values<float>(n * 3);
  std::vector<float> interleaved(n * 3);
  for (std::size_t v = 0; v < n; ++v) {
    for (std::size_t c = 0; c < 3; ++c) interleaved[v * 3 + c] = planar[c * n + v];
  }
  for (int version : {1, 2}) {
    for (bool gz : {false, true}) {
      for (bool big : {false, true}) {
        SCOPED_TRACE(std::to_string(version) + (gz ? " gz" : "") + (big ? " big" : ""));
        TempDir dir;
        NiftiSpec s{.version = version, .big = big, .dim = {5, 7, 5, 3, 1, 3, 1, 1}, .datatype = 16};
        auto file = concat({nifti_header(s), to_bytes(planar, big)});
        const std::string path = dir.file(gz ? "v.nii.gz" : "v.nii");
        write_file(path, gz ? gzip_bytes(file) : file);
        expect_volume(opener(path), native_bytes(interleaved));
        auto in = brickconv::open_nifti(brickconv::disk_files(), path, {});
        ASSERT_TRUE(in.is_ok());
        EXPECT_EQ((*in)->describe().components, 3u);
      }
    }
  }
}

TEST(ImporterNifti, HeaderAndImagePairsAndOneSlice) {
  TempDir dir;
  const auto values = test_values<std::int16_t>(7 * 5 * 3);
  NiftiSpec s{.big = true, .datatype = 4, .vox_offset = 0, .magic = std::string("ni1\0", 4)};
  auto hdr = nifti_header(s);
  hdr.resize(348);
  write_file(dir.file("p.hdr"), hdr);
  write_file(dir.file("p.img"), to_bytes(values, true));
  expect_volume(opener(dir.file("p.hdr")), native_bytes(values));
  write_file(dir.file("q.hdr.gz"), gzip_bytes(hdr));
  write_file(dir.file("q.img.gz"), gzip_bytes(to_bytes(values, true)));
  expect_volume(opener(dir.file("q.hdr.gz")), native_bytes(values));
  std::filesystem::remove(dir.file("p.img"));
  auto in = brickconv::open_nifti(brickconv::disk_files(), dir.file("p.hdr"), {});
  ASSERT_FALSE(in.is_ok());
  EXPECT_EQ(in.status().code(), ErrorCode::kIo);
  EXPECT_NE(in.status().message().find("p.img"), std::string::npos);

  const auto slice = test_values<std::uint16_t>(7 * 5);
  write_file(dir.file("s.nii"),
             concat({nifti_header({.dim = {2, 7, 5, 9, 9, 9, 9, 9}, .datatype = 512}), to_bytes(slice, false)}));
  in = brickconv::open_nifti(brickconv::disk_files(), dir.file("s.nii"), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().dims, (brickfmt::Vec3u{7, 5, 1}));
  expect_volume(opener(dir.file("s.nii")), native_bytes(slice));
}

TEST(ImporterNifti, GeometryAndRescaleMetadata) {
  TempDir dir;
  const auto data = to_bytes(test_values<std::uint8_t>(7 * 5 * 3), false);
  NiftiSpec s{.pixdim = {1, 0.5, -0.75, 2, 0, 0, 0, 0},
              .slope = 2,
              .inter = -1024,
              .qform_code = 1,
              .sform_code = 2,
              .xyzt_units = 2,
              .quatern = {0, 0, 1, 7, 8, 9},
              .srow = {{{0, -0.75, 0, 10}, {0.5, 0, 0, 20}, {0, 0, 2, 30}}}};
  write_file(dir.file("g.nii"), concat({nifti_header(s), data}));
  auto in = brickconv::open_nifti(brickconv::disk_files(), dir.file("g.nii"), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  auto d = (*in)->describe();
  EXPECT_EQ(d.spacing, (brickfmt::Vec3d{0.5, 0.75, 2}));
  EXPECT_EQ(d.origin, (brickfmt::Vec3d{10, 20, 30}));  // sform wins
  EXPECT_EQ(meta(d, "origin_source"), "sform");
  EXPECT_EQ(meta(d, "direction"), "0 1 0 -1 0 0 0 0 1");
  EXPECT_EQ(meta(d, "rescale_slope"), "2");
  EXPECT_EQ(meta(d, "rescale_intercept"), "-1024");
  EXPECT_EQ(meta(d, "spatial_units"), "mm");
  EXPECT_EQ(meta(d, "space"), "RAS");

  s.sform_code = 0;  // qform: quaternion (0,0,1) is 180 degrees about z
  s.slope = 1;
  s.inter = 0;
  write_file(dir.file("q.nii"), concat({nifti_header(s), data}));
  in = brickconv::open_nifti(brickconv::disk_files(), dir.file("q.nii"), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  d = (*in)->describe();
  EXPECT_EQ(d.origin, (brickfmt::Vec3d{7, 8, 9}));
  EXPECT_EQ(meta(d, "direction"), "-1 0 0 0 -1 0 0 0 1");
  EXPECT_EQ(brickfmt::find_metadata(d.metadata, "rescale_slope"), nullptr);

  s = NiftiSpec{.pixdim = {1, 0, NAN, 3, 0, 0, 0, 0}};
  write_file(dir.file("z.nii"), concat({nifti_header(s), data}));
  in = brickconv::open_nifti(brickconv::disk_files(), dir.file("z.nii"), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().spacing, (brickfmt::Vec3d{1, 1, 3}));
  EXPECT_NE(meta((*in)->describe(), "spacing_warning").find("axis y"), std::string::npos);
}

TEST(ImporterNifti, MalformedInputsAreErrors) {
  TempDir dir;
  const auto data = to_bytes(test_values<std::uint8_t>(7 * 5 * 3), false);
  struct Case {
    const char* name;
    std::vector<std::byte> bytes;
    ErrorCode code;
    const char* needle;
  };
  auto big_dims = NiftiSpec{.version = 2, .dim = {3, 1ll << 40, 1ll << 40, 2, 1, 1, 1, 1}};
  auto truncated_gz = gzip_bytes(concat({nifti_header({}), data}));
  truncated_gz.resize(truncated_gz.size() / 2);
  const auto plain = nifti_header({});
  std::vector<Case> cases = {
      {"garbage", text_bytes(std::string(400, 'g')), ErrorCode::kCorrupt, "sizeof_hdr"},
      {"tiny", text_bytes("ab"), ErrorCode::kCorrupt, "too short"},
      {"cut", std::vector<std::byte>(plain.begin(), plain.begin() + 200), ErrorCode::kCorrupt, "348"},
      {"time", concat({nifti_header({.dim = {4, 7, 5, 3, 4, 1, 1, 1}}), data}), ErrorCode::kUnsupported, "4 volumes"},
      {"complex", concat({nifti_header({.datatype = 32}), data}), ErrorCode::kUnsupported, "datatype 32"},
      {"vec", concat({nifti_header({.dim = {5, 7, 5, 3, 1, 5, 1, 1}}), data}), ErrorCode::kUnsupported, "5 vector"},
      {"negative", concat({nifti_header({.dim = {3, 7, -5, 3, 1, 1, 1, 1}}), data}), ErrorCode::kCorrupt, "dim[2]"},
      {"ndim", concat({nifti_header({.dim = {0, 7, 5, 3, 1, 1, 1, 1}}), data}), ErrorCode::kCorrupt, "dim[0]"},
      {"offset", concat({nifti_header({.vox_offset = 100}), data}), ErrorCode::kCorrupt, "vox_offset"},
      {"overflow", nifti_header(big_dims), ErrorCode::kCorrupt, "exceed the limit"},
      {"short", concat({nifti_header({}), std::vector<std::byte>(data.begin(), data.end() - 1)}), ErrorCode::kCorrupt,
       "456"},
      {"analyze", concat({nifti_header({.magic = std::string(4, '\0')}), data}), ErrorCode::kUnsupported, "magic"},
      {"gzcut", truncated_gz, ErrorCode::kCorrupt, "compressed"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.file(std::string(c.name) + (c.name == std::string("gzcut") ? ".nii.gz" : ".nii"));
    write_file(path, c.bytes);
    auto in = brickconv::open_nifti(brickconv::disk_files(), path, {});
    brickfmt::Status s = in.is_ok() ? read_volume(**in, 1).status() : in.status();
    ASSERT_FALSE(s.is_ok());
    EXPECT_EQ(s.code(), c.code) << s.message();
    EXPECT_NE(s.message().find(c.needle), std::string::npos) << s.message();
  }
}

// nibabel (Debian python3-nibabel) writes the files; it also writes the
// expected voxels, x fastest and components interleaved, little-endian.
constexpr const char* kNibabelScript = R"PY(
import sys, numpy as np, nibabel as nib
d = sys.argv[1]
aff = np.diag([0.5, 0.75, 2.0, 1.0]); aff[:3, 3] = [1, 2, 3]
base = np.arange(7 * 5 * 3, dtype=np.float64).reshape((7, 5, 3), order='F') * 3.5 - 100
def save(name, arr, cls, endian, expected):
    hdr = cls.header_class(endianness=endian)
    img = cls(arr, aff, header=hdr)
    img.set_data_dtype(arr.dtype)
    nib.save(img, d + '/' + name)
    open(d + '/' + name + '.expected', 'wb').write(expected.astype(expected.dtype.newbyteorder('<')).tobytes(order='F'))
for t in ['int16', 'float32', 'uint8', 'float64', 'uint16', 'int64', 'int8', 'uint32']:
    a = base.astype(t)
    save(t + '.nii', a, nib.Nifti1Image, '<', a)
    save(t + '_be.nii.gz', a, nib.Nifti1Image, '>', a)
    save(t + '_v2.nii', a, nib.Nifti2Image, '<', a)
    save(t + '_v2be.nii.gz', a, nib.Nifti2Image, '>', a)
v = np.stack([base, -base, base * 2], axis=-1).astype(np.float32).reshape((7, 5, 3, 1, 3))
save('vec.nii.gz', v, nib.Nifti1Image, '<', np.moveaxis(v[:, :, :, 0, :], 3, 0))
)PY";

TEST(ImporterNifti, ReadsFilesWrittenByNibabel) {
  std::optional<std::string> python;
  for (const char* p : {"/usr/bin/python3", "python3"}) {
    if (auto t = find_tool({p}); t && run_command(*t + " -c 'import nibabel'") == 0) {
      python = t;
      break;
    }
  }
  if (!python) GTEST_SKIP() << "no python3 with nibabel (apt-get install python3-nibabel)";
  TempDir dir;
  write_text(dir.file("make.py"), kNibabelScript);
  ASSERT_EQ(run_command(*python + " " + dir.file("make.py") + " " + dir.path().string()), 0);
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    const std::string path = entry.path().string();
    if (!path.ends_with(".nii") && !path.ends_with(".nii.gz")) continue;
    SCOPED_TRACE(path);
    ++files;
    expect_volume(opener(path), read_file_bytes(path + ".expected"));
    auto in = brickconv::open_nifti(brickconv::disk_files(), path, {});
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    EXPECT_EQ((*in)->describe().spacing, (brickfmt::Vec3d{0.5, 0.75, 2}));
    EXPECT_EQ((*in)->describe().origin, (brickfmt::Vec3d{1, 2, 3}));
    EXPECT_EQ(brickfmt::find_metadata((*in)->describe().metadata, "rescale_slope"), nullptr);
  }
  EXPECT_EQ(files, 33);
}

}  // namespace
