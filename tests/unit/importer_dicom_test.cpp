// The DICOM importer: series written with GDCM itself (shuffled file names and
// Instance Numbers, an oblique slice normal, rescale, PHI), ordering by
// position, spacing and gaps, several series, enhanced multi-frame objects,
// compressed transfer syntaxes, --rescale, the privacy filter, errors, damaged
// files (never a crash). Real files written by other software:
// importer_dicom_real_files_test.cpp.
#include <gdcmDataSet.h>
#include <gdcmImage.h>
#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageWriter.h>
#include <gdcmReader.h>
#include <gdcmUIDGenerator.h>
#include <gdcmWriter.h>
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "dicom_test_util.hpp"
#include "fixtures_util.hpp"
#include "importers/dicom/dicom_series.hpp"
#include "importers/importers.hpp"
#include "metadata_privacy.hpp"

namespace {

using brickfmt::ErrorCode;
using brickfmt::VoxelType;
using namespace brickfmt_test;
using V3 = std::array<double, 3>;

// An oblique orientation: rows along kRow, columns along kCol, slices along kNormal.
constexpr V3 kRow{0.8, 0.6, 0.0};
constexpr V3 kCol{-0.36, 0.48, 0.8};
constexpr V3 kNormal{0.48, -0.64, 0.6};
constexpr V3 kOrigin{-12.5, 30.25, 101.0};
constexpr double kStep = 2.5;

V3 along(double k) {
  return {kOrigin[0] + k * kStep * kNormal[0], kOrigin[1] + k * kStep * kNormal[1],
          kOrigin[2] + k * kStep * kNormal[2]};
}

// One file to write.
struct DicomFile {
  std::string path;
  unsigned columns = 13, rows = 11, frames = 1;
  gdcm::PixelFormat format = gdcm::PixelFormat::INT16;
  std::vector<std::byte> pixels;  // little-endian, frame after frame
  V3 position = kOrigin;
  double spacing_x = 0.7, spacing_y = 0.8, spacing_z = kStep;  // z: multi-frame objects
  double slope = 1, intercept = 0;
  std::string series_uid = "1.2.826.0.1.3680043.9.7777.1";
  int series_number = 1, instance_number = 1;
  std::string modality = "CT";
  gdcm::TransferSyntax::TSType ts = gdcm::TransferSyntax::ExplicitVRLittleEndian;
};

void put_text(gdcm::DataSet& ds, std::uint16_t g, std::uint16_t e, gdcm::VR vr, std::string v) {
  if (v.size() % 2) v += vr == gdcm::VR::UI ? '\0' : ' ';
  gdcm::DataElement de(gdcm::Tag(g, e));
  de.SetVR(vr);
  de.SetByteValue(v.data(), static_cast<gdcm::VL::Type>(v.size()));
  ds.Replace(de);
}

// The identifying attributes every fixture carries.
constexpr const char* kPatientName = "Doe^Jane";
constexpr const char* kPatientId = "PID-31337";
constexpr const char* kInstitution = "Saint Elsewhere Hospital";
constexpr const char* kDescription = "HEAD 2.5mm for Jane";
constexpr const char* kStudyUid = "1.2.826.0.1.3680043.9.7777.900";

void write_dicom(const DicomFile& f) {
  brickconv::detail::GdcmGuard quiet;  // GDCM's messages go to the importer's sink, not the test log
  gdcm::SmartPointer<gdcm::Image> im = new gdcm::Image;
  im->SetNumberOfDimensions(f.frames > 1 ? 3 : 2);
  im->SetDimension(0, f.columns);
  im->SetDimension(1, f.rows);
  if (f.frames > 1) im->SetDimension(2, f.frames);
  im->SetPixelFormat(f.format);
  im->SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
  im->SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  const double spacing[3] = {f.spacing_x, f.spacing_y, f.spacing_z};
  im->SetSpacing(spacing);
  const double origin[3] = {f.position[0], f.position[1], f.position[2]};
  im->SetOrigin(origin);
  im->SetOrigin(2, f.position[2]);  // a 2-D image keeps only x and y otherwise
  const double dir[6] = {kRow[0], kRow[1], kRow[2], kCol[0], kCol[1], kCol[2]};
  im->SetDirectionCosines(dir);
  im->SetSlope(f.slope);
  im->SetIntercept(f.intercept);
  gdcm::DataElement pd(gdcm::Tag(0x7fe0, 0x0010));
  pd.SetByteValue(reinterpret_cast<const char*>(f.pixels.data()), static_cast<gdcm::VL::Type>(f.pixels.size()));
  im->SetDataElement(pd);
  gdcm::ImageChangeTransferSyntax change;
  const gdcm::Image* out = &*im;
  if (f.ts != gdcm::TransferSyntax::ExplicitVRLittleEndian) {
    change.SetTransferSyntax(f.ts);
    change.SetInput(*im);
    ASSERT_TRUE(change.Change()) << "GDCM cannot encode " << gdcm::TransferSyntax::GetTSString(f.ts);
    out = &change.GetOutput();
  }
  gdcm::ImageWriter w;
  w.SetImage(*out);
  w.SetFileName(f.path.c_str());
  gdcm::DataSet& ds = w.GetFile().GetDataSet();
  if (f.frames > 1) put_text(ds, 0x0008, 0x0016, gdcm::VR::UI, "1.2.840.10008.5.1.4.1.1.2.1");  // Enhanced CT
  put_text(ds, 0x0020, 0x000e, gdcm::VR::UI, f.series_uid);
  put_text(ds, 0x0020, 0x000d, gdcm::VR::UI, kStudyUid);
  put_text(ds, 0x0020, 0x0011, gdcm::VR::IS, std::to_string(f.series_number));
  put_text(ds, 0x0020, 0x0013, gdcm::VR::IS, std::to_string(f.instance_number));
  put_text(ds, 0x0008, 0x0060, gdcm::VR::CS, f.modality);
  put_text(ds, 0x0010, 0x0010, gdcm::VR::PN, kPatientName);
  put_text(ds, 0x0010, 0x0020, gdcm::VR::LO, kPatientId);
  put_text(ds, 0x0010, 0x0030, gdcm::VR::DA, "19700101");
  put_text(ds, 0x0008, 0x0080, gdcm::VR::LO, kInstitution);
  put_text(ds, 0x0008, 0x103e, gdcm::VR::LO, kDescription);
  put_text(ds, 0x0008, 0x0090, gdcm::VR::PN, "House^Gregory");
  put_text(ds, 0x0018, 0x0050, gdcm::VR::DS, "1.25");  // Slice Thickness: not the spacing
  ASSERT_TRUE(w.Write()) << f.path;
}

// Edits a written file: removes `tag` (or replaces it by `value` when given).
void edit_dicom(const std::string& path, gdcm::Tag tag, std::optional<std::string> value = std::nullopt,
                gdcm::VR vr = gdcm::VR::DS) {
  brickconv::detail::GdcmGuard quiet;
  gdcm::Reader r;
  r.SetFileName(path.c_str());
  ASSERT_TRUE(r.Read()) << path;
  gdcm::DataSet& ds = r.GetFile().GetDataSet();
  if (value) {
    put_text(ds, tag.GetGroup(), tag.GetElement(), vr, *value);
  } else {
    ds.Remove(tag);
  }
  gdcm::Writer w;
  w.SetFile(r.GetFile());
  w.SetFileName(path.c_str());
  ASSERT_TRUE(w.Write()) << path;
}

template <class T>
std::vector<std::byte> le_bytes(const std::vector<T>& v) {
  return to_bytes(v, false);
}

// Slice k's values: distinct across slices and pixels, negative and positive.
std::vector<std::int16_t> slice_values(int k, unsigned columns = 13, unsigned rows = 11, int salt = 0) {
  std::vector<std::int16_t> v(std::size_t{columns} * rows);
  for (unsigned y = 0; y < rows; ++y) {
    for (unsigned x = 0; x < columns; ++x)
      v[y * columns + x] =
          static_cast<std::int16_t>(k * 977 - 3000 + static_cast<int>(y) * 131 + static_cast<int>(x) * 7 + salt);
  }
  return v;
}

// A series of n slices along kNormal in a directory: file names and Instance
// Numbers are shuffled, so only the positions give the order.
struct Series {
  std::vector<DicomFile> files;      // in position order
  std::vector<std::int16_t> volume;  // all slices, in position order
  std::string uid;
};

Series write_series(const TempDir& dir, std::size_t n, const std::string& uid, int series_number, unsigned seed,
                    gdcm::TransferSyntax::TSType ts = gdcm::TransferSyntax::ExplicitVRLittleEndian, double slope = 0.5,
                    double intercept = -1024) {
  Series s;
  s.uid = uid;
  std::mt19937 rng(seed);
  std::vector<int> instance(n);
  std::iota(instance.begin(), instance.end(), 1);
  std::shuffle(instance.begin(), instance.end(), rng);
  for (std::size_t k = 0; k < n; ++k) {
    DicomFile f;
    f.path = dir.file("s" + std::to_string(series_number) + "_" + std::to_string(rng() % 100000) + "_" +
                      std::to_string(k * 7919 % 13) + ".dcm");
    const auto values = slice_values(static_cast<int>(k), 13, 11, series_number);
    f.pixels = le_bytes(values);
    f.position = along(static_cast<double>(k));
    f.slope = slope;
    f.intercept = intercept;
    f.series_uid = uid;
    f.series_number = series_number;
    f.instance_number = instance[k];
    f.ts = ts;
    write_dicom(f);
    s.files.push_back(f);
    s.volume.insert(s.volume.end(), values.begin(), values.end());
  }
  return s;
}

brickconv::OpenResult open_dir(const std::string& path, brickconv::ImportOptions o = {}) {
  return brickconv::open_dicom(brickconv::disk_files(), path, o);
}

template <class T>
std::vector<T> read_all(brickconv::VolumeInput& in, std::uint64_t slab = 1) {
  auto bytes = read_volume(in, slab);
  EXPECT_TRUE(bytes.is_ok()) << bytes.status().message();
  if (!bytes) return {};
  std::vector<T> v(bytes->size() / sizeof(T));
  std::memcpy(v.data(), bytes->data(), bytes->size());
  return v;
}

// --- ordering and geometry ----------------------------------------------------

TEST(DicomImporter, OrdersAnObliqueSeriesByPositionNotByNameOrInstanceNumber) {
  TempDir dir;
  const Series s = write_series(dir, 7, "1.2.826.0.1.3680043.9.7777.1", 4, 11);
  auto in = open_dir(dir.path().string());
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const auto& d = (*in)->describe();
  EXPECT_EQ((*in)->format_name(), "dicom");
  EXPECT_EQ(d.dims, (brickfmt::Vec3u{13, 11, 7}));
  EXPECT_EQ(d.type, VoxelType::kI16);
  EXPECT_EQ(d.components, 1u);
  EXPECT_EQ(read_all<std::int16_t>(**in, 1), s.volume);
  // Slabs of several slices read the same values.
  auto again = open_dir(dir.path().string());
  ASSERT_TRUE(again.is_ok());
  EXPECT_EQ(read_all<std::int16_t>(**again, 3), s.volume);
}

TEST(DicomImporter, SpacingFromPositionsDirectionAndOriginFromTheFirstSlice) {
  TempDir dir;
  write_series(dir, 7, "1.2.826.0.1.3680043.9.7777.1", 4, 12);
  auto in = open_dir(dir.path().string());
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const auto& d = (*in)->describe();
  EXPECT_NEAR(d.spacing[0], 0.7, 1e-9);    // Pixel Spacing's column spacing
  EXPECT_NEAR(d.spacing[1], 0.8, 1e-9);    // ... and row spacing
  EXPECT_NEAR(d.spacing[2], kStep, 1e-6);  // from the positions, not Slice Thickness (1.25)
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(d.origin[a], kOrigin[a], 1e-6);
  const std::vector<double> dir9 = nums(meta(d, "direction"));
  ASSERT_EQ(dir9.size(), 9u);
  const V3 axes[3] = {kRow, kCol, kNormal};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(dir9[r * 3 + c], axes[r][c], 1e-6) << "direction " << r << "," << c;
  }
  EXPECT_EQ(meta(d, "space"), "LPS");
  EXPECT_EQ(meta(d, "rescale_slope"), "0.5");
  EXPECT_EQ(meta(d, "rescale_intercept"), "-1024");
  EXPECT_EQ(meta(d, "units"), "HU");
  EXPECT_EQ(meta(d, "dicom.Modality"), "CT");
  EXPECT_EQ(meta(d, "dicom.slices"), "7");
  EXPECT_EQ(meta(d, "dicom.TransferSyntaxUID"), "1.2.840.10008.1.2.1");
  EXPECT_EQ(meta(d, "source_format"), "dicom");
  EXPECT_EQ(brickfmt::find_metadata(d.metadata, "slice_spacing_warning"), nullptr);
  EXPECT_EQ(joined_warnings(**in), "");
}

// A CT or MR with a slice left out is not the anatomy: an error by default,
// converted with a warning naming the gap when missing slices are allowed.
TEST(DicomImporter, AMissingSliceIsAnErrorUnlessAllowed) {
  TempDir dir;
  Series s = write_series(dir, 7, "1.2.826.0.1.3680043.9.7777.1", 4, 13);
  std::filesystem::remove(s.files[3].path);
  auto refused = open_dir(dir.path().string());
  ASSERT_FALSE(refused.is_ok());
  EXPECT_EQ(refused.status().code(), ErrorCode::kCorrupt);
  const std::string& m = refused.status().message();
  EXPECT_NE(m.find("show about 1 missing slice(s)"), std::string::npos) << m;
  EXPECT_NE(m.find("5 mm between slice 3"), std::string::npos) << m;
  EXPECT_NE(m.find("--allow-missing-slices"), std::string::npos) << m;
  brickconv::ImportOptions allow;
  allow.allow_missing_slices = true;
  auto in = open_dir(dir.path().string(), allow);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const auto& d = (*in)->describe();
  EXPECT_EQ(d.dims[2], 6u);
  EXPECT_NEAR(d.spacing[2], kStep, 1e-6);
  const std::string w = joined_warnings(**in);
  EXPECT_NE(w.find("not evenly spaced"), std::string::npos) << w;
  EXPECT_NE(w.find("5 mm between slice 3"), std::string::npos) << w;
  EXPECT_NE(w.find("about 1 slice missing"), std::string::npos) << w;
  EXPECT_NE(w.find(s.files[2].path), std::string::npos) << w;
  EXPECT_NE(w.find(s.files[4].path), std::string::npos) << w;
  EXPECT_NE(meta(d, "slice_spacing_warning").find("about 1 slice missing"), std::string::npos);
}

TEST(DicomImporter, UnevenSpacingIsReported) {
  TempDir dir;
  Series s = write_series(dir, 5, "1.2.826.0.1.3680043.9.7777.1", 4, 14);
  const V3 p = along(3.4);  // slice 4 moved: steps 2.5 2.5 2.5·1.4 2.5·0.6
  edit_dicom(s.files[3].path, gdcm::Tag(0x0020, 0x0032),
             std::to_string(p[0]) + "\\" + std::to_string(p[1]) + "\\" + std::to_string(p[2]));
  auto in = open_dir(dir.path().string());
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const std::string w = joined_warnings(**in);
  EXPECT_NE(w.find("3.5 mm between slice 3"), std::string::npos) << w;
  EXPECT_NE(w.find("1.5 mm between slice 4"), std::string::npos) << w;
  EXPECT_EQ(w.find("missing"), std::string::npos) << w;
}

// --- several series --------------------------------------------------------------

TEST(DicomImporter, PicksTheLargestSeriesAndSaysSo) {
  TempDir dir;
  const Series big = write_series(dir, 7, "1.2.826.0.1.3680043.9.7777.2", 5, 15);
  const Series small = write_series(dir, 4, "1.2.826.0.1.3680043.9.7777.3", 2, 16);
  auto in = open_dir(dir.path().string());
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().dims[2], 7u);
  EXPECT_EQ(read_all<std::int16_t>(**in), big.volume);
  // Listed by Series Number: the small one (2) first.
  EXPECT_EQ(meta((*in)->describe(), "dicom.series_selected"), "2 of 2 (the largest; choose another with --series)");
  const std::string w = joined_warnings(**in);
  EXPECT_NE(w.find("holds 2 series"), std::string::npos) << w;
  EXPECT_NE(w.find("#1: series number 2, CT, 13x11, 4 slices, UID " + small.uid), std::string::npos) << w;
  EXPECT_NE(w.find("#2: series number 5, CT, 13x11, 7 slices, UID " + big.uid), std::string::npos) << w;
}

TEST(DicomImporter, SeriesOptionPicksByNumberOrUid) {
  TempDir dir;
  write_series(dir, 7, "1.2.826.0.1.3680043.9.7777.2", 5, 17);
  const Series small = write_series(dir, 4, "1.2.826.0.1.3680043.9.7777.3", 2, 18);
  for (const std::string& choice : {std::string("1"), small.uid}) {
    brickconv::ImportOptions o;
    o.series = choice;
    auto in = open_dir(dir.path().string(), o);
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    EXPECT_EQ((*in)->describe().dims[2], 4u) << choice;
    EXPECT_EQ(read_all<std::int16_t>(**in), small.volume) << choice;
    EXPECT_EQ(meta((*in)->describe(), "dicom.series_selected"), "1 of 2 (--series)");
  }
}

TEST(DicomImporter, UnknownSeriesIsAnErrorThatListsTheSeries) {
  TempDir dir;
  write_series(dir, 3, "1.2.826.0.1.3680043.9.7777.2", 5, 19);
  write_series(dir, 2, "1.2.826.0.1.3680043.9.7777.3", 2, 20);
  for (const std::string choice : {"3", "0", "1.2.3.4.5", "T1 axial"}) {
    brickconv::ImportOptions o;
    o.series = choice;
    auto in = open_dir(dir.path().string(), o);
    ASSERT_FALSE(in.is_ok()) << choice;
    EXPECT_EQ(in.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(in.status().message().find("no series '" + choice + "'"), std::string::npos) << in.status().message();
    EXPECT_NE(in.status().message().find("#2: series number 5"), std::string::npos) << in.status().message();
  }
}

TEST(DicomImporter, ListOfFilesIsOneCollection) {
  TempDir dir;
  const Series s = write_series(dir, 4, "1.2.826.0.1.3680043.9.7777.1", 1, 21);
  brickconv::ImportOptions o;
  for (std::size_t i = 1; i < s.files.size(); ++i) o.more_inputs.push_back(s.files[(i * 3) % 4].path);
  auto in = brickconv::open_dicom(brickconv::disk_files(), s.files[0].path, o);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ(read_all<std::int16_t>(**in), s.volume);
}

// --- multi-frame and compressed -------------------------------------------------

TEST(DicomImporter, ReadsAnEnhancedMultiFrameObject) {
  for (auto ts : {gdcm::TransferSyntax::ExplicitVRLittleEndian, gdcm::TransferSyntax::JPEGLSLossless,
                  gdcm::TransferSyntax::RLELossless, gdcm::TransferSyntax::JPEG2000Lossless}) {
    SCOPED_TRACE(gdcm::TransferSyntax::GetTSString(ts));
    TempDir dir;
    DicomFile f;
    f.path = dir.file("enhanced.dcm");
    f.frames = 5;
    std::vector<std::int16_t> all;
    for (int k = 0; k < 5; ++k) {
      const auto v = slice_values(k);
      all.insert(all.end(), v.begin(), v.end());
    }
    f.pixels = le_bytes(all);
    f.ts = ts;
    f.slope = 1;
    f.intercept = -1024;
    write_dicom(f);
    auto in = brickconv::open_dicom(brickconv::disk_files(), f.path, {});
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    const auto& d = (*in)->describe();
    EXPECT_EQ(d.dims, (brickfmt::Vec3u{13, 11, 5}));
    EXPECT_NEAR(d.spacing[2], kStep, 1e-6);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(d.origin[a], kOrigin[a], 1e-6);
    EXPECT_NEAR(nums(meta(d, "direction"))[6], kNormal[0], 1e-6);
    EXPECT_EQ(meta(d, "dicom.NumberOfFrames"), "5");
    EXPECT_EQ(meta(d, "rescale_intercept"), "-1024");
    EXPECT_EQ(read_all<std::int16_t>(**in, 2), all);
  }
}

TEST(DicomImporter, ReadsCompressedTransferSyntaxes) {
  for (auto ts : {gdcm::TransferSyntax::RLELossless, gdcm::TransferSyntax::JPEGLSLossless,
                  gdcm::TransferSyntax::JPEG2000Lossless, gdcm::TransferSyntax::JPEGLosslessProcess14_1,
                  gdcm::TransferSyntax::ImplicitVRLittleEndian, gdcm::TransferSyntax::ExplicitVRBigEndian}) {
    SCOPED_TRACE(gdcm::TransferSyntax::GetTSString(ts));
    TempDir dir;
    const Series s = write_series(dir, 4, "1.2.826.0.1.3680043.9.7777.1", 1, 22, ts);
    auto in = open_dir(dir.path().string());
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    EXPECT_EQ(meta((*in)->describe(), "dicom.TransferSyntaxUID"), gdcm::TransferSyntax::GetTSString(ts));
    EXPECT_EQ(read_all<std::int16_t>(**in), s.volume);
  }
}

TEST(DicomImporter, ReadsUnsigned8And16BitAndMasksUnusedBits) {
  TempDir dir;
  // 8-bit unsigned, JPEG-LS.
  DicomFile f8;
  f8.path = dir.file("u8.dcm");
  f8.format = gdcm::PixelFormat::UINT8;
  std::vector<std::uint8_t> v8(13 * 11);
  for (std::size_t i = 0; i < v8.size(); ++i) v8[i] = static_cast<std::uint8_t>(i * 37);
  f8.pixels = le_bytes(v8);
  f8.ts = gdcm::TransferSyntax::JPEGLSLossless;
  write_dicom(f8);
  auto in8 = brickconv::open_dicom(brickconv::disk_files(), f8.path, {});
  ASSERT_TRUE(in8.is_ok()) << in8.status().message();
  EXPECT_EQ((*in8)->describe().type, VoxelType::kU8);
  EXPECT_EQ(read_all<std::uint8_t>(**in8), v8);
  // 12 of 16 bits unsigned, with garbage above bit 11 that must not survive.
  DicomFile f12;
  f12.path = dir.file("u12.dcm");
  f12.format = gdcm::PixelFormat(1, 16, 12, 11, 0);
  std::vector<std::uint16_t> v12(13 * 11), dirty(13 * 11);
  for (std::size_t i = 0; i < v12.size(); ++i) {
    v12[i] = static_cast<std::uint16_t>((i * 331) & 0x0fff);
    dirty[i] = static_cast<std::uint16_t>(v12[i] | 0xa000);
  }
  f12.pixels = le_bytes(dirty);
  write_dicom(f12);
  auto in12 = brickconv::open_dicom(brickconv::disk_files(), f12.path, {});
  ASSERT_TRUE(in12.is_ok()) << in12.status().message();
  EXPECT_EQ((*in12)->describe().type, VoxelType::kU16);
  EXPECT_EQ(read_all<std::uint16_t>(**in12), v12);
}

// --- rescale ----------------------------------------------------------------------

TEST(DicomImporter, RescaleStoresPhysicalValuesInTheSmallestExactType) {
  struct Case {
    double slope, intercept;
    VoxelType expected;
  };
  for (const Case c : {Case{1, -1024, VoxelType::kI32}, Case{2, 0, VoxelType::kI32}, Case{0.5, -1024, VoxelType::kF32},
                       Case{1e-6, 1000, VoxelType::kF64}}) {
    SCOPED_TRACE(std::to_string(c.slope) + " " + std::to_string(c.intercept));
    TempDir dir;
    const Series s = write_series(dir, 3, "1.2.826.0.1.3680043.9.7777.1", 1, 23,
                                  gdcm::TransferSyntax::ExplicitVRLittleEndian, c.slope, c.intercept);
    brickconv::ImportOptions o;
    o.rescale = true;
    auto in = open_dir(dir.path().string(), o);
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    const auto& d = (*in)->describe();
    EXPECT_EQ(d.type, c.expected);
    EXPECT_EQ(brickfmt::find_metadata(d.metadata, "rescale_slope"), nullptr);  // already applied
    EXPECT_NE(meta(d, "rescale_applied").find(brickfmt::voxel_type_name(c.expected)), std::string::npos)
        << meta(d, "rescale_applied");
    auto bytes = read_volume(**in, 2);
    ASSERT_TRUE(bytes.is_ok()) << bytes.status().message();
    for (std::size_t i = 0; i < s.volume.size(); ++i) {
      const double want = c.slope * s.volume[i] + c.intercept;
      double got = 0;
      if (c.expected == VoxelType::kI32) {
        std::int32_t v;
        std::memcpy(&v, &(*bytes)[i * 4], 4);
        got = v;
        ASSERT_EQ(got, want) << i;
      } else if (c.expected == VoxelType::kF32) {
        float v;
        std::memcpy(&v, &(*bytes)[i * 4], 4);
        ASSERT_EQ(v, static_cast<float>(want)) << i;
        ASSERT_EQ(std::lround((v - c.intercept) / c.slope), s.volume[i]) << i;  // stored value recoverable
      } else {
        double v;
        std::memcpy(&v, &(*bytes)[i * 8], 8);
        ASSERT_EQ(v, want) << i;
      }
    }
  }
}

TEST(DicomImporter, RescaleOfTwelveBitUnsignedFitsInt16) {
  TempDir dir;
  DicomFile f;
  f.path = dir.file("u12.dcm");
  f.format = gdcm::PixelFormat(1, 16, 12, 11, 0);
  std::vector<std::uint16_t> v(13 * 11);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint16_t>((i * 331) & 0x0fff);
  f.pixels = le_bytes(v);
  f.intercept = -1024;
  write_dicom(f);
  brickconv::ImportOptions o;
  o.rescale = true;
  auto in = brickconv::open_dicom(brickconv::disk_files(), f.path, o);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().type, VoxelType::kI16);  // -1024 .. 3071
  const auto got = read_all<std::int16_t>(**in);
  for (std::size_t i = 0; i < v.size(); ++i) ASSERT_EQ(got[i], v[i] - 1024);
}

TEST(DicomImporter, SlopesThatDifferBetweenSlicesAreApplied) {
  TempDir dir;
  Series s =
      write_series(dir, 3, "1.2.826.0.1.3680043.9.7777.1", 1, 24, gdcm::TransferSyntax::ExplicitVRLittleEndian, 1, 0);
  edit_dicom(s.files[1].path, gdcm::Tag(0x0028, 0x1053), "3");
  auto in = open_dir(dir.path().string());
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().type, VoxelType::kI32);
  EXPECT_NE(joined_warnings(**in).find("differ between slices"), std::string::npos);
  const auto got = read_all<std::int32_t>(**in);
  const std::size_t n = 13 * 11;
  for (std::size_t i = 0; i < s.volume.size(); ++i) ASSERT_EQ(got[i], s.volume[i] * (i / n == 1 ? 3 : 1)) << i;
}

TEST(DicomImporter, PlanRescaleTypes) {
  using brickconv::detail::plan_rescale;
  auto type = [](VoxelType t, unsigned bits, double s, double b) {
    auto p = plan_rescale(t, bits, {s}, {b}, true, "");
    EXPECT_TRUE(p.is_ok());
    return p->apply ? p->out_type : t;
  };
  EXPECT_EQ(type(VoxelType::kU8, 8, 1, 0), VoxelType::kU8);  // identity: nothing to do
  EXPECT_EQ(type(VoxelType::kU8, 8, 1, -128), VoxelType::kI8);
  EXPECT_EQ(type(VoxelType::kU8, 8, 2, 0), VoxelType::kU16);
  EXPECT_EQ(type(VoxelType::kI16, 16, 1, -1024), VoxelType::kI32);
  EXPECT_EQ(type(VoxelType::kI16, 12, 1, -1024), VoxelType::kI16);
  EXPECT_EQ(type(VoxelType::kU32, 32, 1, -1), VoxelType::kI64);
  EXPECT_EQ(type(VoxelType::kU16, 16, 0.25, 0), VoxelType::kF32);
  EXPECT_EQ(type(VoxelType::kU32, 32, 0.25, 0), VoxelType::kF64);
  EXPECT_FALSE(plan_rescale(VoxelType::kU8, 8, {0.0}, {0.0}, true, "").is_ok());
}

// --- privacy ----------------------------------------------------------------------

TEST(DicomImporter, IdentifyingAttributesAreWithheldWithoutKeepPhi) {
  TempDir dir;
  const Series s = write_series(dir, 3, "1.2.826.0.1.3680043.9.7777.77", 1, 25);
  auto in = open_dir(dir.path().string());
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  // The importer reads them (for --keep-phi) ...
  EXPECT_EQ(meta((*in)->describe(), "dicom.PatientName"), kPatientName);
  EXPECT_EQ(meta((*in)->describe(), "dicom.SeriesDescription"), kDescription);
  // ... and brick-convert's filter keeps none of them.
  brickconv::PrivacyFilteredSource filtered(**in);
  const auto& kept = filtered.describe().metadata;
  EXPECT_GT(filtered.withheld(), 8u);
  for (const auto& [k, v] : kept) {
    for (const std::string& secret : {std::string(kPatientName), std::string("Doe"), std::string(kPatientId),
                                      std::string(kInstitution), std::string(kDescription), std::string("House"),
                                      std::string("19700101"), std::string(kStudyUid), s.uid, dir.path().string()}) {
      EXPECT_EQ(v.find(secret), std::string::npos) << k << " = " << v;
    }
    if (k != "dicom.ImageOrientationPatient") {
      EXPECT_EQ(k.find("Patient"), std::string::npos) << k;
    }
  }
  // The technical attributes stay.
  for (const char* k : {"dicom.Modality", "dicom.Rows", "dicom.Columns", "dicom.BitsStored", "dicom.TransferSyntaxUID",
                        "dicom.ImageOrientationPatient", "dicom.PixelSpacing", "dicom.series_selected", "direction",
                        "rescale_slope", "rescale_intercept", "space"})
    EXPECT_NE(brickfmt::find_metadata(kept, k), nullptr) << k;
  // Every dicom.* key the importer writes is classified (no technical key lost by accident).
  for (const auto& [k, v] : (*in)->describe().metadata) {
    const bool identifying = k.find("Patient") != std::string::npos || k.find("Study") != std::string::npos ||
                             k.find("Institution") != std::string::npos || k.find("Physician") != std::string::npos ||
                             k.find("Description") != std::string::npos || k.find("UID") != std::string::npos ||
                             k.find("Date") != std::string::npos || k.find("Time") != std::string::npos ||
                             k == "source_file" || k == "dicom.Manufacturer";
    if (k == "dicom.SOPClassUID" || k == "dicom.TransferSyntaxUID" || k == "dicom.ImageOrientationPatient") continue;
    if (k == "dicom.RepetitionTime" || k == "dicom.EchoTime") continue;
    EXPECT_EQ(brickconv::may_identify_patient(k), identifying) << k;
  }
}

// --- errors -----------------------------------------------------------------------

TEST(DicomImporter, ErrorsNameTheFileAndTheProblem) {
  TempDir dir;
  {
    auto in = brickconv::open_dicom(brickconv::disk_files(), dir.file("nowhere"), {});
    ASSERT_FALSE(in.is_ok());
    EXPECT_EQ(in.status().code(), ErrorCode::kIo);
    EXPECT_NE(in.status().message().find("nowhere' does not exist"), std::string::npos) << in.status().message();
  }
  {
    write_text(dir.file("notes.txt"), "not an image\n");
    auto in = brickconv::open_dicom(brickconv::disk_files(), dir.path().string(), {});
    ASSERT_FALSE(in.is_ok());
    EXPECT_NE(in.status().message().find("no DICOM image files among 1 file(s)"), std::string::npos)
        << in.status().message();
    auto named = brickconv::open_dicom(brickconv::disk_files(), dir.file("notes.txt"), {});
    ASSERT_FALSE(named.is_ok());
    EXPECT_NE(named.status().message().find("notes.txt': not a DICOM file"), std::string::npos)
        << named.status().message();
  }
  auto expect_error = [](const TempDir& d, const std::string& file, const std::string& what) {
    auto in = brickconv::open_dicom(brickconv::disk_files(), d.path().string(), {});
    ASSERT_FALSE(in.is_ok()) << what;
    EXPECT_NE(in.status().message().find(file), std::string::npos) << in.status().message();
    EXPECT_NE(in.status().message().find(what), std::string::npos) << in.status().message();
  };
  {
    TempDir d;
    Series s = write_series(d, 4, "1.2.826.0.1.3680043.9.7777.1", 1, 26);
    DicomFile odd = s.files[2];
    odd.columns = 12;
    odd.pixels = le_bytes(slice_values(2, 12, 11));
    write_dicom(odd);
    expect_error(d, odd.path, "Columns x Rows");
  }
  {
    TempDir d;
    Series s = write_series(d, 4, "1.2.826.0.1.3680043.9.7777.1", 1, 27);
    DicomFile odd = s.files[1];
    odd.format = gdcm::PixelFormat::UINT8;
    odd.pixels.resize(13 * 11);
    write_dicom(odd);
    expect_error(d, odd.path, "Bits Allocated 8");
  }
  {
    TempDir d;
    Series s = write_series(d, 4, "1.2.826.0.1.3680043.9.7777.1", 1, 28);
    edit_dicom(s.files[2].path, gdcm::Tag(0x0020, 0x0032));
    expect_error(d, s.files[2].path, "no Image Position (Patient)");
  }
  {
    TempDir d;
    Series s = write_series(d, 4, "1.2.826.0.1.3680043.9.7777.1", 1, 29);
    DicomFile twin = s.files[1];
    twin.path = d.file("twin.dcm");
    write_dicom(twin);
    expect_error(d, "twin.dcm", "lie at the same position");
  }
  {
    TempDir d;
    Series s = write_series(d, 4, "1.2.826.0.1.3680043.9.7777.1", 1, 30);
    const auto bytes = read_file_bytes(s.files[1].path);
    write_file(s.files[1].path, std::span(bytes).first(bytes.size() - 40));
    expect_error(d, s.files[1].path, "truncated");
    auto named = brickconv::open_dicom(brickconv::disk_files(), s.files[1].path, {});
    ASSERT_FALSE(named.is_ok());
    EXPECT_NE(named.status().message().find("truncated"), std::string::npos) << named.status().message();
  }
}

// A file of the series that cannot be read (here its File Meta Information
// is garbled, so even its series is unknown) would leave a slice out: an
// error by default; skipped, with the gap, when missing slices are allowed.
TEST(DicomImporter, AGarbledFileInADirectoryIsAnErrorUnlessAllowed) {
  TempDir d;
  Series s = write_series(d, 5, "1.2.826.0.1.3680043.9.7777.1", 1, 31);
  auto bytes = read_file_bytes(s.files[2].path);
  for (std::size_t i = 140; i < 150; ++i) bytes[i] = std::byte{0xee};  // inside the File Meta Information
  write_file(s.files[2].path, bytes);
  auto refused = brickconv::open_dicom(brickconv::disk_files(), d.path().string(), {});
  ASSERT_FALSE(refused.is_ok());
  EXPECT_EQ(refused.status().code(), ErrorCode::kCorrupt);
  const std::string& m = refused.status().message();
  EXPECT_NE(m.find("'" + s.files[2].path + "' (its series cannot be told)"), std::string::npos) << m;
  EXPECT_NE(m.find("malformed at byte"), std::string::npos) << m;
  EXPECT_NE(m.find("--allow-missing-slices"), std::string::npos) << m;
  brickconv::ImportOptions allow;
  allow.allow_missing_slices = true;
  auto in = brickconv::open_dicom(brickconv::disk_files(), d.path().string(), allow);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const std::string w = joined_warnings(**in);
  EXPECT_NE(w.find("skipped a damaged or unsupported file: '" + s.files[2].path + "'"), std::string::npos) << w;
  EXPECT_NE(w.find("about 1 slice missing"), std::string::npos) << w;
  auto named = brickconv::open_dicom(brickconv::disk_files(), s.files[2].path, {});
  ASSERT_FALSE(named.is_ok());
  EXPECT_EQ(named.status().code(), ErrorCode::kCorrupt);
  EXPECT_NE(named.status().message().find("malformed at byte"), std::string::npos) << named.status().message();
}

// The file cut short just after its Series Instance UID (so its header cannot
// be read, but its series is known).
void cut_after_series_uid(const std::string& path, const std::string& uid) {
  auto bytes = read_file_bytes(path);
  const std::string text = as_text(bytes);
  const auto at = text.find(uid);
  ASSERT_NE(at, std::string::npos);
  bytes.resize(at + uid.size() + 12);
  write_file(path, bytes);
}

// Damage in another series does not touch the one converted: a warning.
// Damage in the converted one names the file and its series.
TEST(DicomImporter, AFileOfAnotherSeriesThatCannotBeReadIsSkipped) {
  TempDir d;
  const Series big = write_series(d, 5, "1.2.826.0.1.3680043.9.7777.2", 5, 41);
  const Series small = write_series(d, 3, "1.2.826.0.1.3680043.9.7777.3", 2, 42);
  cut_after_series_uid(small.files[1].path, small.uid);
  auto in = brickconv::open_dicom(brickconv::disk_files(), d.path().string(), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ(read_all<std::int16_t>(**in), big.volume);
  EXPECT_NE(joined_warnings(**in).find("skipped a damaged or unsupported file: '" + small.files[1].path + "'"),
            std::string::npos)
      << joined_warnings(**in);
  brickconv::ImportOptions o;
  o.series = small.uid;
  auto refused = brickconv::open_dicom(brickconv::disk_files(), d.path().string(), o);
  ASSERT_FALSE(refused.is_ok());
  EXPECT_NE(refused.status().message().find("'" + small.files[1].path + "' (of this series)"), std::string::npos)
      << refused.status().message();
}

// A file of the series whose pixel data are cut short: refused (naming the
// file), or left out with a warning when missing slices are allowed.
TEST(DicomImporter, AllowingMissingSlicesLeavesOutAFileWithTruncatedPixelData) {
  TempDir d;
  Series s = write_series(d, 5, "1.2.826.0.1.3680043.9.7777.1", 1, 43);
  const auto bytes = read_file_bytes(s.files[4].path);  // the last slice: no gap shows
  write_file(s.files[4].path, std::span(bytes).first(bytes.size() - 40));
  auto refused = brickconv::open_dicom(brickconv::disk_files(), d.path().string(), {});
  ASSERT_FALSE(refused.is_ok());
  EXPECT_NE(refused.status().message().find(s.files[4].path), std::string::npos) << refused.status().message();
  brickconv::ImportOptions allow;
  allow.allow_missing_slices = true;
  auto in = brickconv::open_dicom(brickconv::disk_files(), d.path().string(), allow);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().dims[2], 4u);
  EXPECT_EQ(read_all<std::int16_t>(**in), std::vector<std::int16_t>(s.volume.begin(), s.volume.end() - 13 * 11));
  EXPECT_NE(joined_warnings(**in).find("skipped '" + s.files[4].path + "' (--allow-missing-slices)"), std::string::npos)
      << joined_warnings(**in);
}

// Regression (issue 11, defect 5): a real GE MR series had 2.5 MB of zero
// bytes after Pixel Data in one file, read without complaint by GDCM, DCMTK
// and pydicom, but skipped here as "malformed ... element (0000,0000) has no
// valid VR", leaving 19 of 20 slices. Trailing zeros are padding.
TEST(DicomImporter, ZeroBytesAfterTheLastElementArePadding) {
  TempDir d;
  Series s = write_series(d, 5, "1.2.826.0.1.3680043.9.7777.1", 1, 44);
  auto padded = read_file_bytes(s.files[2].path);
  padded.resize(padded.size() + 2'500'000, std::byte{0});
  write_file(s.files[2].path, padded);
  auto in = brickconv::open_dicom(brickconv::disk_files(), d.path().string(), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().dims[2], 5u);
  EXPECT_EQ(read_all<std::int16_t>(**in), s.volume);
  EXPECT_EQ(joined_warnings(**in), "");
  // Zeros followed by anything else are no padding: the file is damaged.
  padded.push_back(std::byte{1});
  write_file(s.files[2].path, padded);
  auto damaged = brickconv::open_dicom(brickconv::disk_files(), s.files[2].path, {});
  ASSERT_FALSE(damaged.is_ok());
  EXPECT_NE(damaged.status().message().find("no valid VR"), std::string::npos) << damaged.status().message();
}

// In implicit VR, zero bytes read as empty (0000,0000) elements: zeros that
// end in anything else are damage (an error), found with one pass over them,
// not one pass per 8-byte "element" (quadratic: minutes for a fuzzer's input).
TEST(DicomImporter, ZerosThatEndInOtherBytesAreDamageFoundInOnePass) {
  TempDir d;
  Series s = write_series(d, 3, "1.2.826.0.1.3680043.9.7777.1", 1, 45, gdcm::TransferSyntax::ImplicitVRLittleEndian);
  auto padded = read_file_bytes(s.files[1].path);
  const std::size_t intact = padded.size();
  padded.resize(intact + (4u << 20), std::byte{0});
  padded.push_back(std::byte{1});
  write_file(s.files[1].path, padded);
  const auto start = std::chrono::steady_clock::now();
  auto damaged = brickconv::open_dicom(brickconv::disk_files(), s.files[1].path, {});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_FALSE(damaged.is_ok());
  EXPECT_EQ(damaged.status().code(), ErrorCode::kCorrupt);
  EXPECT_NE(damaged.status().message().find("ends inside an element header"), std::string::npos)
      << damaged.status().message();
  // One pass over 4 MiB takes milliseconds; a pass per element, hours.
  EXPECT_LT(seconds, 20.0);
  // The same zeros without the last byte are padding.
  padded.pop_back();
  write_file(s.files[1].path, padded);
  auto in = brickconv::open_dicom(brickconv::disk_files(), d.path().string(), {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ(read_all<std::int16_t>(**in), s.volume);
}

// GDCM aborts the process on many damaged files: the importer must check them
// first. Every cut and every damaged byte gives a value or an error, never a crash.
TEST(DicomImporter, DamagedFilesGiveErrorsNotCrashes) {
  for (auto ts : {gdcm::TransferSyntax::ExplicitVRLittleEndian, gdcm::TransferSyntax::ImplicitVRLittleEndian,
                  gdcm::TransferSyntax::RLELossless, gdcm::TransferSyntax::JPEGLSLossless}) {
    SCOPED_TRACE(gdcm::TransferSyntax::GetTSString(ts));
    TempDir d;
    DicomFile f;
    f.path = d.file("good.dcm");
    f.frames = 2;
    auto v = slice_values(0);
    auto v1 = slice_values(1);
    v.insert(v.end(), v1.begin(), v1.end());
    f.pixels = le_bytes(v);
    f.ts = ts;
    write_dicom(f);
    {
      auto intact = brickconv::open_dicom(brickconv::disk_files(), f.path, {});
      ASSERT_TRUE(intact.is_ok()) << intact.status().message();
      ASSERT_TRUE(read_volume(**intact, 1).is_ok());
    }
    const auto good = read_file_bytes(f.path);
    if (const char* keep = std::getenv("BRICKFMT_KEEP_DICOM_FUZZ")) {
      std::filesystem::copy_file(f.path, std::string(keep) + "/good_" + std::to_string(static_cast<int>(ts)) + ".dcm",
                                 std::filesystem::copy_options::overwrite_existing);
    }
    std::mt19937 rng(7);
    const std::string bad = d.file("bad.dcm");
    int opened = 0, failed = 0;
    auto attempt = [&](std::span<const std::byte> bytes) {
      write_file(bad, bytes);
      if (const char* keep = std::getenv("BRICKFMT_KEEP_DICOM_FUZZ"))  // the last case tried survives a crash
        std::filesystem::copy_file(bad, std::string(keep) + "/last.dcm",
                                   std::filesystem::copy_options::overwrite_existing);
      auto in = brickconv::open_dicom(brickconv::disk_files(), bad, {});
      if (!in) {
        ++failed;
        EXPECT_FALSE(in.status().message().empty());
        return;
      }
      ++opened;
      auto all = read_volume(**in, 1);
      (void)all;  // a value or an error; reaching here is the test
    };
    for (std::size_t cut = 0; cut < good.size(); cut += std::max<std::size_t>(1, good.size() / 150)) {
      attempt(std::span(good).first(cut));
    }
    for (int i = 0; i < 150; ++i) {
      auto b = good;
      for (int k = 0; k < 3; ++k) b[rng() % b.size()] = static_cast<std::byte>(rng());
      attempt(b);
    }
    EXPECT_GT(failed, 100);
    EXPECT_GT(opened, 0);
  }
}

// --- detection ----------------------------------------------------------------------

TEST(DicomImporter, DetectedFromADirectoryOrAFile) {
  TempDir dir;
  const Series s = write_series(dir, 3, "1.2.826.0.1.3680043.9.7777.1", 1, 32);
  std::filesystem::create_directories(dir.path() / "sub");
  std::filesystem::rename(s.files[0].path, (dir.path() / "sub" / "IM0001").string());  // no extension, one level down
  auto from_dir = brickconv::open_volume(dir.path().string() + "/", "", {});
  ASSERT_TRUE(from_dir.is_ok()) << from_dir.status().message();
  EXPECT_EQ((*from_dir)->format_name(), "dicom");
  EXPECT_EQ(read_all<std::int16_t>(**from_dir), s.volume);
  EXPECT_EQ(meta((*from_dir)->describe(), "source_file"), dir.path().filename().string());
  auto from_file = brickconv::open_volume((dir.path() / "sub" / "IM0001").string(), "", {});
  ASSERT_TRUE(from_file.is_ok()) << from_file.status().message();
  EXPECT_EQ((*from_file)->format_name(), "dicom");
  EXPECT_EQ((*from_file)->describe().dims[2], 1u);
}

}  // namespace
