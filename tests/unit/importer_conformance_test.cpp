// The importer conformance suite (in the manner of OpenImageIO's
// imageinout_test and TensorStore's shared driver tests): every importer in
// the registry, given its fixtures as named in-memory files through the
// byte-source seam (and the same files on disk), must
//   * be listed with at least one fixture here;
//   * have a probe that accepts its own fixtures and rejects the others'
//     (where formats really overlap, e.g. netCDF-4 files are HDF5 files, the
//     fixture says so), and be the importer the registry detects;
//   * describe the volume completely (dims, type, components, spacing,
//     origin, source_format) and read the same from memory as from disk;
//   * return the reference for every z-range: single slices, slabs of every
//     depth (the last one partial), the whole volume, ranges in any order;
//   * refuse ranges outside the volume and wrong buffer sizes (kInvalidArgument);
//   * give an error for every truncation of its files -- or, where the cut
//     removed nothing the volume needs (a PNG's IEND), exactly the reference:
//     never success with missing data -- and never crash on garbled bytes.
#include <gdcmImage.h>
#include <gdcmImageWriter.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <netcdf.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <random>
#include <set>

#include "byte_source.hpp"
#include "fixtures_util.hpp"
#include "importers/dicom/dicom_series.hpp"
#include "importers/importers.hpp"
#include "netcdf_fixtures.hpp"

namespace {

using brickfmt::ErrorCode;
using brickfmt::VoxelType;
using namespace brickfmt_test;

constexpr std::uint64_t kNx = 9, kNy = 7, kNz = 5;

struct Fixture {
  std::string label;     // the test name's suffix
  std::string importer;  // its registry name
  std::string input;     // the name given to open_volume, relative to the fixture root
  std::vector<std::string> files;
  std::string damaged;  // the file truncated and garbled ("" = the importer reads no bytes)
  brickconv::ImportOptions options;
  brickfmt::Vec3u dims{kNx, kNy, kNz};
  VoxelType type = VoxelType::kU8;
  std::uint32_t components = 1;
  brickfmt::Vec3d spacing{1, 1, 1};
  std::vector<std::byte> reference;  // the volume, x fastest, native byte order
  std::set<std::string> also_probed_by;
  bool detected_by_probe = true;  // raw is only chosen by --dims/--type
};

const TempDir& root() {
  static TempDir dir;
  return dir;
}

std::string disk(const std::string& name) { return root().file(name); }

// --- writers ------------------------------------------------------------------------

void write_nrrd(Fixture& f) {
  const auto v = test_values<std::uint16_t>(kNx * kNy * kNz, 3);
  const std::string header =
      "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 9 7 5\nspacings: 0.5 0.75 2\nencoding: raw\nendian: big\n\n";
  write_file(disk("vol.nrrd"), concat({text_bytes(header), to_bytes(v, true)}));
  f.files = {"vol.nrrd"};
  f.type = VoxelType::kU16;
  f.spacing = {0.5, 0.75, 2};
  f.reference = native_bytes(v);
}

void write_detached_gzip_nrrd(Fixture& f) {
  const auto v = test_values<float>(kNx * kNy * kNz, 4);
  std::filesystem::create_directories(disk("nhdr"));
  write_text(disk("nhdr/vol.nhdr"),
             "NRRD0005\ntype: float\ndimension: 3\nsizes: 9 7 5\nencoding: gzip\nendian: little\n"
             "data file: vol.raw.gz\n");
  write_file(disk("nhdr/vol.raw.gz"), gzip_bytes(to_bytes(v, false)));
  f.files = {"nhdr/vol.nhdr", "nhdr/vol.raw.gz"};
  f.damaged = "nhdr/vol.raw.gz";
  f.type = VoxelType::kF32;
  f.reference = native_bytes(v);
}

void write_metaimage(Fixture& f) {
  const auto v = test_values<std::int16_t>(kNx * kNy * kNz * 2, 5);
  const std::string header =
      "ObjectType = Image\nNDims = 3\nDimSize = 9 7 5\nElementType = MET_SHORT\nElementNumberOfChannels = 2\n"
      "ElementSpacing = 1 1 3\nBinaryDataByteOrderMSB = False\nElementDataFile = LOCAL\n";
  write_file(disk("vol.mha"), concat({text_bytes(header), to_bytes(v, false)}));
  f.files = {"vol.mha"};
  f.type = VoxelType::kI16;
  f.components = 2;
  f.spacing = {1, 1, 3};
  f.reference = native_bytes(v);
}

template <class T>
void put(std::vector<std::byte>& b, std::size_t at, T v) {
  std::memcpy(&b[at], &v, sizeof v);
}

void write_nifti_gz(Fixture& f) {
  const auto v = test_values<float>(kNx * kNy * kNz, 6);
  std::vector<std::byte> hdr(352);  // the 348-byte NIfTI-1 header and an empty extension flag
  put<std::int32_t>(hdr, 0, 348);
  const std::int16_t dim[8] = {3, kNx, kNy, kNz, 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) put<std::int16_t>(hdr, 40 + 2 * i, dim[i]);
  put<std::int16_t>(hdr, 70, 16);  // float32
  put<std::int16_t>(hdr, 72, 32);
  const float pixdim[4] = {1, 1.5f, 1.5f, 2.5f};
  for (int i = 0; i < 4; ++i) put<float>(hdr, 76 + 4 * i, pixdim[i]);
  put<float>(hdr, 108, 352.0f);
  std::memcpy(&hdr[344], "n+1", 4);
  write_file(disk("vol.nii.gz"), gzip_bytes(concat({hdr, native_bytes(v)})));
  f.files = {"vol.nii.gz"};
  f.type = VoxelType::kF32;
  f.spacing = {1.5, 1.5, 2.5};
  f.reference = native_bytes(v);
}

void write_raw(Fixture& f) {
  const auto v = test_values<std::int16_t>(kNx * kNy * kNz, 7);
  std::filesystem::create_directories(disk("raw"));
  write_file(disk("raw/vol.raw"), to_bytes(v, false));
  f.files = {"raw/vol.raw"};
  f.type = VoxelType::kI16;
  f.options.dims = brickfmt::Vec3u{kNx, kNy, kNz};
  f.options.type = VoxelType::kI16;
  f.detected_by_probe = false;
  f.reference = native_bytes(v);
}

void write_synthetic(Fixture& f) {
  std::vector<std::int32_t> v(kNx * kNy * kNz);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::int32_t>(i);  // ramp: the voxel's index
  f.input = "synth:ramp:9x7x5:i32";
  f.type = VoxelType::kI32;
  f.reference = native_bytes(v);
}

template <class T>
void write_netcdf_file(const std::string& name, int cmode, nc_type type, const std::vector<T>& values) {
  write_netcdf_zyx(disk(name), cmode, type, values, {kNz, kNy, kNx});
}

void write_netcdf_classic(Fixture& f) {
  const auto v = test_values<std::int16_t>(kNx * kNy * kNz, 8);
  write_netcdf_file("vol.nc", 0, NC_SHORT, v);
  f.files = {"vol.nc"};
  f.type = VoxelType::kI16;
  f.reference = native_bytes(v);
}

void write_netcdf4(Fixture& f) {
  const auto v = test_values<float>(kNx * kNy * kNz, 9);
  write_netcdf_file("vol4.nc", NC_NETCDF4, NC_FLOAT, v);
  f.files = {"vol4.nc"};
  f.type = VoxelType::kF32;
  f.also_probed_by = {"hdf5"};  // a netCDF-4 file is an HDF5 file (the registry asks netcdf first)
  f.reference = native_bytes(v);
}

void write_hdf5(Fixture& f) {
  const auto v = test_values<std::int32_t>(kNx * kNy * kNz, 10);
  hid_t file = H5Fcreate(disk("vol.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  const hsize_t chunks[3] = {2, 4, 4}, dims[3] = {kNz, kNy, kNx};
  H5Pset_chunk(dcpl, 3, chunks);
  H5Pset_deflate(dcpl, 6);
  hid_t space = H5Screate_simple(3, dims, nullptr);
  hid_t d = H5Dcreate2(file, "/g/vol", H5T_STD_I32BE, space, lcpl, dcpl, H5P_DEFAULT);
  ASSERT_GE(d, 0);
  ASSERT_GE(H5Dwrite(d, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  H5Dclose(d);
  H5Sclose(space);
  H5Pclose(dcpl);
  H5Pclose(lcpl);
  H5Fclose(file);
  f.files = {"vol.h5"};
  f.type = VoxelType::kI32;
  f.reference = native_bytes(v);
}

template <class T>
void write_oiio(const std::string& path, int pages, OIIO::TypeDesc type, const std::vector<T>& pixels) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out) << OIIO::geterror();
  const OIIO::ImageSpec spec(static_cast<int>(kNx), static_cast<int>(kNy), 1, type);
  for (int p = 0; p < pages; ++p) {
    ASSERT_TRUE(out->open(path, spec, p == 0 ? OIIO::ImageOutput::Create : OIIO::ImageOutput::AppendSubimage))
        << out->geterror();
    ASSERT_TRUE(out->write_image(type, pixels.data() + static_cast<std::size_t>(p) * kNx * kNy)) << out->geterror();
  }
  ASSERT_TRUE(out->close());
}

void write_multipage_tiff(Fixture& f) {
  const auto v = test_values<std::uint16_t>(kNx * kNy * kNz, 11);
  write_oiio(disk("stack.tif"), static_cast<int>(kNz), OIIO::TypeDesc::UINT16, v);
  f.files = {"stack.tif"};
  f.type = VoxelType::kU16;
  f.reference = native_bytes(v);
}

void write_png_directory(Fixture& f) {
  const auto v = test_values<std::uint8_t>(kNx * kNy * kNz, 12);
  std::filesystem::create_directories(disk("png"));
  const char* names[kNz] = {"s1.png", "s2.png", "s3.png", "s10.png", "s11.png"};  // natural order
  for (std::size_t z = 0; z < kNz; ++z) {
    const std::vector<std::uint8_t> slice(v.begin() + static_cast<std::ptrdiff_t>(z * kNx * kNy),
                                          v.begin() + static_cast<std::ptrdiff_t>((z + 1) * kNx * kNy));
    write_oiio(disk(std::string("png/") + names[z]), 1, OIIO::TypeDesc::UINT8, slice);
    f.files.push_back(std::string("png/") + names[z]);
  }
  f.input = "png";
  f.damaged = "png/s3.png";
  f.reference = native_bytes(v);
}

void write_dicom_series(Fixture& f) {
  const auto v = test_values<std::int16_t>(kNx * kNy * kNz, 13);
  std::filesystem::create_directories(disk("dcm"));
  for (std::size_t z = 0; z < kNz; ++z) {
    brickconv::detail::GdcmGuard quiet;
    gdcm::SmartPointer<gdcm::Image> im = new gdcm::Image;
    im->SetNumberOfDimensions(2);
    im->SetDimension(0, kNx);
    im->SetDimension(1, kNy);
    im->SetPixelFormat(gdcm::PixelFormat::INT16);
    im->SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
    im->SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
    const double spacing[3] = {0.5, 0.5, 1}, origin[3] = {-3, 4, 2.5 * static_cast<double>(z)};
    const double dir[6] = {1, 0, 0, 0, 1, 0};
    im->SetSpacing(spacing);
    im->SetOrigin(origin);
    im->SetOrigin(2, origin[2]);  // a 2-D image keeps only x and y otherwise
    im->SetDirectionCosines(dir);
    const auto px = to_bytes(std::vector<std::int16_t>(v.begin() + static_cast<std::ptrdiff_t>(z * kNx * kNy),
                                                       v.begin() + static_cast<std::ptrdiff_t>((z + 1) * kNx * kNy)),
                             false);
    gdcm::DataElement pd(gdcm::Tag(0x7fe0, 0x0010));
    pd.SetByteValue(reinterpret_cast<const char*>(px.data()), static_cast<gdcm::VL::Type>(px.size()));
    im->SetDataElement(pd);
    gdcm::ImageWriter w;
    w.SetImage(*im);
    const std::string name = "dcm/im" + std::to_string(4 - z) + ".dcm";  // names against position order
    w.SetFileName(disk(name).c_str());
    // A CT (not GDCM's default, a secondary capture without geometry) of one series.
    for (const auto& [tag, value] :
         {std::pair{gdcm::Tag(0x0008, 0x0060), std::string("CT")},
          std::pair{gdcm::Tag(0x0020, 0x000e), std::string("1.2.826.0.1.3680043.9.7777.77")}}) {
      gdcm::DataElement de(tag);
      de.SetByteValue(value.data(), static_cast<gdcm::VL::Type>(value.size()));
      w.GetFile().GetDataSet().Replace(de);
    }
    ASSERT_TRUE(w.Write()) << name;
    f.files.push_back(name);
  }
  f.input = "dcm";
  f.damaged = "dcm/im2.dcm";
  f.type = VoxelType::kI16;
  f.spacing = {0.5, 0.5, 2.5};
  f.reference = native_bytes(v);
}

struct Maker {
  const char* label;
  const char* importer;
  void (*write)(Fixture&);  // sets files (and input, when it is not the first file)
};

const Maker kMakers[] = {
    {"RawLittleEndian", "raw", write_raw},
    {"NrrdAttachedBigEndian", "nrrd", write_nrrd},
    {"NrrdDetachedGzip", "nrrd", write_detached_gzip_nrrd},
    {"MetaImageLocalTwoChannels", "metaimage", write_metaimage},
    {"NiftiGzip", "nifti", write_nifti_gz},
    {"SyntheticRamp", "synthetic", write_synthetic},
    {"NetcdfClassic", "netcdf", write_netcdf_classic},
    {"Netcdf4", "netcdf", write_netcdf4},
    {"Hdf5ChunkedDeflated", "hdf5", write_hdf5},
    {"ImageStackMultiPageTiff", "imagestack", write_multipage_tiff},
    {"ImageStackPngDirectory", "imagestack", write_png_directory},
    {"DicomSeries", "dicom", write_dicom_series},
};

const std::vector<Fixture>& fixtures() {
  static const std::vector<Fixture> all = [] {
    std::vector<Fixture> v;
    for (const Maker& m : kMakers) {
      Fixture f;
      f.label = m.label;
      f.importer = m.importer;
      m.write(f);
      if (f.input.empty() && !f.files.empty()) f.input = f.files.front();
      if (f.damaged.empty() && !f.files.empty()) f.damaged = f.files.front();
      v.push_back(std::move(f));
    }
    return v;
  }();
  return all;
}

const Fixture& fixture(const std::string& label) {
  for (const Fixture& f : fixtures()) {
    if (f.label == label) return f;
  }
  throw std::runtime_error("no fixture " + label);
}

// The fixture's files in memory, under the names the fixture uses; `replace`
// swaps one file's bytes (a damaged copy).
std::shared_ptr<brickconv::MemoryFiles> in_memory(const Fixture& f, const std::string& replace = "",
                                                  std::span<const std::byte> bytes = {}) {
  auto files = std::make_shared<brickconv::MemoryFiles>();
  for (const std::string& name : f.files) {
    if (name == replace) {
      files->add(name, bytes);
    } else {
      files->add(name, read_file_bytes(disk(name)));
    }
  }
  return files;
}

brickconv::OpenResult open_fixture(const Fixture& f, std::shared_ptr<const brickconv::InputFiles> files) {
  return brickconv::open_volume(std::move(files), f.input, f.importer, f.options);
}

brickconv::OpenResult open_from_disk(const Fixture& f) {
  const std::string input = f.files.empty() ? f.input : disk(f.input);
  return brickconv::open_volume(brickconv::disk_files(), input, f.importer, f.options);
}

std::uint64_t slice_bytes(const Fixture& f) {
  return f.dims[0] * f.dims[1] * brickfmt::voxel_type_size(f.type) * f.components;
}

std::vector<std::byte> reference_slab(const Fixture& f, std::uint64_t z0, std::uint64_t nz) {
  const auto s = slice_bytes(f);
  return {f.reference.begin() + static_cast<std::ptrdiff_t>(z0 * s),
          f.reference.begin() + static_cast<std::ptrdiff_t>((z0 + nz) * s)};
}

class ImporterConformance : public ::testing::TestWithParam<std::string> {
 protected:
  const Fixture& f() const { return fixture(GetParam()); }
};

std::vector<std::string> labels(bool with_files_only) {
  std::vector<std::string> out;
  for (const Maker& m : kMakers) {
    if (!with_files_only || std::string_view(m.importer) != "synthetic") out.push_back(m.label);
  }
  return out;
}

// The fixtures held in one file (or none): what open_volume_in_memory takes.
std::vector<std::string> single_file_labels() {
  std::vector<std::string> out;
  for (const Fixture& f : fixtures()) {
    if (f.files.size() <= 1 && f.input == (f.files.empty() ? f.input : f.files.front())) out.push_back(f.label);
  }
  return out;
}

// --- the suite -----------------------------------------------------------------------

TEST(ImporterConformanceSuite, EveryRegisteredImporterHasAFixture) {
  std::set<std::string> covered;
  for (const Maker& m : kMakers) covered.insert(m.importer);
  for (const auto& info : brickconv::importers())
    EXPECT_TRUE(covered.count(std::string(info.name))) << info.name << " has no conformance fixture";
}

TEST_P(ImporterConformance, DescribesTheVolumeCompletely) {
  auto in = open_fixture(f(), in_memory(f()));
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const brickfmt::VolumeDesc& d = (*in)->describe();
  EXPECT_EQ((*in)->format_name(), f().importer);
  EXPECT_EQ(d.dims, f().dims);
  EXPECT_EQ(d.type, f().type);
  EXPECT_EQ(d.components, f().components);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(d.spacing[a], f().spacing[a], 1e-6 * f().spacing[a]) << "axis " << a;
    EXPECT_TRUE(std::isfinite(d.origin[a])) << "axis " << a;
  }
  EXPECT_EQ(meta(d, "source_format"), f().importer);
}

// Text from the disk copy, with the fixture root taken out of paths: what
// the memory copy (whose names are relative to the root) says.
std::string without_root(std::string s) {
  const std::string root_dir = root().path().string() + "/";
  for (std::size_t at; (at = s.find(root_dir)) != std::string::npos;) s.erase(at, root_dir.size());
  return s;
}

TEST_P(ImporterConformance, ReadsTheSameFromMemoryAsFromDisk) {
  auto mem = open_fixture(f(), in_memory(f()));
  auto file = open_from_disk(f());
  ASSERT_TRUE(mem.is_ok()) << mem.status().message();
  ASSERT_TRUE(file.is_ok()) << file.status().message();
  const auto& a = (*mem)->describe();
  const auto& b = (*file)->describe();
  EXPECT_EQ(a.dims, b.dims);
  EXPECT_EQ(a.type, b.type);
  EXPECT_EQ(a.components, b.components);
  EXPECT_EQ(a.spacing, b.spacing);
  EXPECT_EQ(a.origin, b.origin);
  brickfmt::Metadata md = b.metadata;
  for (auto& kv : md) kv.second = without_root(kv.second);
  EXPECT_EQ(a.metadata, md);
  std::vector<std::string> warnings = (*file)->warnings();
  for (auto& w : warnings) w = without_root(w);
  EXPECT_EQ((*mem)->warnings(), warnings);
  auto va = read_volume(**mem, 2);
  auto vb = read_volume(**file, 2);
  ASSERT_TRUE(va.is_ok()) << va.status().message();
  ASSERT_TRUE(vb.is_ok()) << vb.status().message();
  EXPECT_TRUE(*va == f().reference);
  EXPECT_TRUE(*vb == f().reference);
}

TEST_P(ImporterConformance, EveryZRangeEqualsTheReference) {
  const std::uint64_t nz = f().dims[2];
  // Slabs of every depth in z order, as the builder asks (the last one partial).
  for (std::uint64_t depth = 1; depth <= nz; ++depth) {
    SCOPED_TRACE("slabs of " + std::to_string(depth));
    auto in = open_fixture(f(), in_memory(f()));
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    auto all = read_volume(**in, depth);
    ASSERT_TRUE(all.is_ok()) << all.status().message();
    EXPECT_TRUE(*all == f().reference);
  }
  // Every range, in an order that goes back and forth, on one source.
  auto in = open_fixture(f(), in_memory(f()));
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  std::vector<std::pair<std::uint64_t, std::uint64_t>> ranges;
  for (std::uint64_t z0 = 0; z0 < nz; ++z0) {
    for (std::uint64_t n = 1; z0 + n <= nz; ++n) ranges.emplace_back(z0, n);
  }
  std::shuffle(ranges.begin(), ranges.end(), std::mt19937(5));
  for (const auto& [z0, n] : ranges) {
    SCOPED_TRACE("slices " + std::to_string(z0) + " + " + std::to_string(n));
    std::vector<std::byte> got(n * slice_bytes(f()));
    const brickfmt::Status s = (*in)->read_slab(z0, n, got);
    ASSERT_TRUE(s.is_ok()) << s.message();
    EXPECT_TRUE(got == reference_slab(f(), z0, n));
  }
}

TEST_P(ImporterConformance, RangesOutsideTheVolumeAreErrors) {
  auto in = open_fixture(f(), in_memory(f()));
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const std::uint64_t nz = f().dims[2], s = slice_bytes(f());
  std::vector<std::byte> buf(2 * s);
  const std::pair<std::uint64_t, std::uint64_t> outside[] = {
      {nz, 1}, {nz - 1, 2}, {0, nz + 1}, {UINT64_MAX, 1}, {1, UINT64_MAX}, {UINT64_MAX, UINT64_MAX}};
  for (const auto& [z0, n] : outside) {
    SCOPED_TRACE("slices " + std::to_string(z0) + " + " + std::to_string(n));
    const brickfmt::Status st = (*in)->read_slab(z0, n, std::span(buf).first(n == 1 ? s : 2 * s));
    ASSERT_FALSE(st.is_ok());
    EXPECT_EQ(st.code(), ErrorCode::kInvalidArgument) << st.message();
  }
  for (std::size_t wrong : {s - 1, s + 1, std::size_t{0}}) {
    const brickfmt::Status st = (*in)->read_slab(0, 1, std::span(buf).first(wrong));
    ASSERT_FALSE(st.is_ok()) << "a buffer of " << wrong << " bytes for one slice of " << s;
    EXPECT_EQ(st.code(), ErrorCode::kInvalidArgument) << st.message();
  }
  // The source still works after the refusals.
  std::vector<std::byte> last(s);
  ASSERT_TRUE((*in)->read_slab(nz - 1, 1, last).is_ok());
  EXPECT_TRUE(last == reference_slab(f(), nz - 1, 1));
}

TEST_P(ImporterConformance, ProbeAcceptsItsOwnFixturesAndRejectsTheOthers) {
  auto files = in_memory(f());
  std::string head;
  if (files->kind(f().input) == brickconv::EntryKind::kFile) {
    auto src = files->open(f().input);
    ASSERT_TRUE(src.is_ok());
    head = *brickconv::read_head(**src, 4096);
  }
  const auto head_bytes = std::as_bytes(std::span<const char>(head.data(), head.size()));
  for (const auto& info : brickconv::importers()) {
    const std::string name(info.name);
    const bool want = f().detected_by_probe && (name == f().importer || f().also_probed_by.count(name));
    // Directories and patterns are probed before a head is read (an empty head), files with their head.
    const bool got = info.probe(*files, f().input, head_bytes) || (head.empty() && info.probe(*files, f().input, {}));
    EXPECT_EQ(got, want) << name << "'s probe on " << f().input;
  }
  // The registry detects the fixture as its importer.
  auto in = brickconv::open_volume(files, f().input, "", f().options);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->format_name(), f().importer);
}

INSTANTIATE_TEST_SUITE_P(Importers, ImporterConformance, ::testing::ValuesIn(labels(false)),
                         [](const auto& p) { return p.param; });

// The fuzz targets' entry point: one blob in memory, a format name, every slab read.
class ImporterFromOneBlob : public ImporterConformance {};

TEST_P(ImporterFromOneBlob, OpensThroughTheInMemoryEntryPoint) {
  const std::vector<std::byte> blob =
      f().files.empty() ? text_bytes(f().input) : read_file_bytes(disk(f().files.front()));
  auto in = brickconv::open_volume_in_memory(f().importer, blob, f().options);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().dims, f().dims);
  ASSERT_TRUE(brickconv::read_every_slab(**in, 2 * slice_bytes(f()), f().reference.size()).is_ok());
  auto all = read_volume(**in, 3);
  ASSERT_TRUE(all.is_ok()) << all.status().message();
  EXPECT_TRUE(*all == f().reference);
  // The limits hold before anything is read: a slab, and the volume.
  const brickfmt::Status slab = brickconv::read_every_slab(**in, slice_bytes(f()) - 1);
  EXPECT_EQ(slab.code(), ErrorCode::kOutOfMemory) << slab.message();
  const brickfmt::Status volume = brickconv::read_every_slab(**in, UINT64_MAX, f().reference.size() - 1);
  EXPECT_EQ(volume.code(), ErrorCode::kOutOfMemory) << volume.message();
}

INSTANTIATE_TEST_SUITE_P(Importers, ImporterFromOneBlob, ::testing::ValuesIn(single_file_labels()),
                         [](const auto& p) { return p.param; });

TEST(ImporterRegistry, AnUnknownFormatIsAnErrorNotRaw) {
  const Fixture& raw = fixture("RawLittleEndian");
  for (const char* name : {"rwa", "RAW", "dicom2", " "}) {
    auto in = brickconv::open_volume(in_memory(raw), raw.input, name, raw.options);
    ASSERT_FALSE(in.is_ok()) << name;
    EXPECT_EQ(in.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(in.status().message().find("unknown --format '" + std::string(name) + "'"), std::string::npos)
        << in.status().message();
    EXPECT_NE(in.status().message().find("synthetic, nrrd, metaimage"), std::string::npos) << in.status().message();
  }
  EXPECT_EQ(brickconv::find_importer("rwa"), nullptr);
  EXPECT_EQ(brickconv::open_volume_in_memory("rwa", {}, {}).status().code(), ErrorCode::kInvalidArgument);
}

TEST(ImporterRegistry, OptionsAnImporterDoesNotTakeAreRefused) {
  const Fixture& nrrd = fixture("NrrdAttachedBigEndian");
  struct Case {
    const char* flag;
    void (*set)(brickconv::ImportOptions&);
    const char* takers;
  };
  const Case cases[] = {
      {"--series", [](brickconv::ImportOptions& o) { o.series = "2"; }, "dicom"},
      {"--allow-missing-slices", [](brickconv::ImportOptions& o) { o.allow_missing_slices = true; }, "dicom"},
      {"--rescale", [](brickconv::ImportOptions& o) { o.rescale = true; }, "netcdf and dicom"},
      {"--variable", [](brickconv::ImportOptions& o) { o.variable = "v"; }, "netcdf"},
      {"--dataset", [](brickconv::ImportOptions& o) { o.dataset = "/v"; }, "hdf5"},
      {"--time", [](brickconv::ImportOptions& o) { o.time_index = 0; }, "netcdf"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.flag);
    brickconv::ImportOptions o;
    c.set(o);
    auto in = brickconv::open_volume(in_memory(nrrd), nrrd.input, "", o);
    ASSERT_FALSE(in.is_ok());
    EXPECT_EQ(in.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(in.status().message().find(std::string(c.flag) + " applies to " + c.takers + " input"), std::string::npos)
        << in.status().message();
  }
  // What the registry lists as taken is taken.
  const auto* dicom = brickconv::find_importer("dicom");
  ASSERT_NE(dicom, nullptr);
  EXPECT_TRUE(dicom->takes.allow_missing_slices && dicom->takes.series && dicom->reads_file_sets);
  brickconv::ImportOptions more;
  more.more_inputs = {"other.nrrd"};
  auto several = brickconv::open_volume(in_memory(nrrd), nrrd.input, "nrrd", more);
  EXPECT_NE(several.status().message().find("but nrrd reads one"), std::string::npos) << several.status().message();
}

// Damage: the fixture's `damaged` file cut short, and garbled.
class ImporterDamage : public ImporterConformance {};

// Opens a truncated copy and reads every slab: an error, or exactly the reference.
void expect_error_or_reference(const Fixture& f, std::span<const std::byte> damaged) {
  auto in = open_fixture(f, in_memory(f, f.damaged, damaged));
  if (!in) {
    EXPECT_FALSE(in.status().message().empty());
    return;
  }
  const brickfmt::VolumeDesc& d = (*in)->describe();
  ASSERT_EQ(brickfmt::product(d.dims) * d.voxel_bytes(), f.reference.size())
      << "a truncated file opened as a volume of another size";
  auto all = read_volume(**in, 1);
  if (!all) {
    EXPECT_FALSE(all.status().message().empty());
    return;
  }
  EXPECT_TRUE(*all == f.reference) << "a truncated file read without error, and its data are not the volume's";
}

TEST_P(ImporterDamage, TruncatedFilesGiveAnErrorNeverMissingData) {
  const auto good = read_file_bytes(disk(f().damaged));
  std::set<std::size_t> cuts{0, 1, 2, 4, 8, 16, 64, 128, 200, 348};
  for (std::size_t k = 1; k < 16; ++k) cuts.insert(good.size() * k / 16);
  for (std::size_t tail : {1, 2, 4, 8, 16, 64}) cuts.insert(good.size() > tail ? good.size() - tail : 0);
  for (std::size_t cut : cuts) {
    if (cut >= good.size()) continue;
    SCOPED_TRACE(f().damaged + " cut to " + std::to_string(cut) + " of " + std::to_string(good.size()) + " bytes");
    expect_error_or_reference(f(), std::span(good).first(cut));
  }
}

TEST_P(ImporterDamage, GarbledFilesGiveAValueOrAnErrorNeverACrash) {
  const auto good = read_file_bytes(disk(f().damaged));
  std::mt19937 rng(99);
  for (int i = 0; i < 60; ++i) {
    auto bad = good;
    // Headers sit near the start (HDF5's and TIFF's metadata also near the end): aim there.
    const std::size_t span = std::min<std::size_t>(bad.size(), 1024);
    for (int k = 0; k < 1 + static_cast<int>(rng() % 4); ++k) {
      const std::size_t at = (i % 2 == 0) ? rng() % span : bad.size() - 1 - rng() % span;
      bad[at] = static_cast<std::byte>(rng());
    }
    SCOPED_TRACE("garbled copy " + std::to_string(i));
    // Formats without checksums cannot tell a changed voxel from a stored one:
    // a value is fine, as long as reading it is safe (this runs under ASan too).
    auto in = open_fixture(f(), in_memory(f(), f().damaged, bad));
    if (!in) {
      EXPECT_FALSE(in.status().message().empty());
      continue;
    }
    const brickfmt::Status st = brickconv::read_every_slab(**in, 16 << 20, 256 << 20);  // a header may claim any size
    if (!st) {
      EXPECT_FALSE(st.message().empty());
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Importers, ImporterDamage, ::testing::ValuesIn(labels(true)),
                         [](const auto& p) { return p.param; });

}  // namespace
