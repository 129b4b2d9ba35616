// The DICOM importer on real files written by other software (pydicom's test data,
// Debian python3-pydicom), compared value for value with what GDCM's and DCMTK's own
// tools extract: every transfer syntax GDCM decodes, RLE, a GE file with zero padding
// after Pixel Data, multi-frame objects, a real CT series and a directory of many series.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "dicom_test_util.hpp"
#include "fixtures_util.hpp"
#include "importers/importers.hpp"

namespace {

using brickfmt::ErrorCode;
using brickfmt::VoxelType;
using namespace brickfmt_test;

// pydicom's test files (Debian python3-pydicom): the same MR image in six
// transfer syntaxes, a CT slice, real CT and MR series, an RT Dose multi-frame.
const std::string kPydicomData = "/usr/lib/python3/dist-packages/pydicom/data/test_files";

struct GdcmTools {
  std::string conv, raw;
};

std::optional<GdcmTools> gdcm_tools() {
  auto conv = find_tool({"gdcmconv"});
  auto raw = find_tool({"gdcmraw"});
  if (!conv || !raw) return std::nullopt;
  return GdcmTools{*conv, *raw};
}

// The pixel values as GDCM's command-line tools extract them: decompressed to
// explicit little endian by gdcmconv, the Pixel Data value written by gdcmraw.
std::vector<std::byte> gdcm_reference_pixels(const GdcmTools& t, const TempDir& tmp, const std::string& file) {
  const std::string plain = tmp.file("plain.dcm"), raw = tmp.file("pixels.raw");
  EXPECT_EQ(run_command("'" + t.conv + "' --raw '" + file + "' '" + plain + "'"), 0) << file;
  EXPECT_EQ(run_command("'" + t.raw + "' -i '" + plain + "' -o '" + raw + "' -t 7fe0,0010"), 0) << file;
  return read_file_bytes(raw);
}

// Converts through the builder and reads level 0 back from the .brick file.
std::vector<std::byte> convert_level0(brickfmt::SlabSource& src, const TempDir& tmp) {
  brickfmt::BuildOptions opt;
  opt.brick_inner = {8, 8, 8};
  const std::string out = tmp.file("real.brick");
  auto report = brickfmt::build_file(src, opt, out);
  EXPECT_TRUE(report.is_ok()) << report.status().message();
  auto r = brickfmt::Reader::open(out);
  EXPECT_TRUE(r.is_ok()) << r.status().message();
  if (!r) return {};
  const auto& lv = r->level(0);
  std::vector<std::byte> got(brickfmt::product(lv.dims) * src.describe().voxel_bytes());
  EXPECT_TRUE(r->read_box(0, brickfmt::Box{{0, 0, 0}, lv.dims}, got).is_ok());
  return got;
}

TEST(DicomRealFiles, SingleFilesInEveryTransferSyntaxMatchGdcmTools) {
  auto tools = gdcm_tools();
  if (!std::filesystem::exists(kPydicomData) || !tools)
    GTEST_SKIP() << "pydicom's test files or gdcmconv/gdcmraw not installed (apt-get install python3-pydicom "
                    "libgdcm-tools)";
  for (const char* name :
       {"MR_small.dcm", "MR_small_bigendian.dcm", "MR_small_implicit.dcm", "MR_small_RLE.dcm",
        "MR_small_jpeg_ls_lossless.dcm", "MR_small_jp2klossless.dcm", "CT_small.dcm", "SC_rgb_rle.dcm", "rtdose.dcm",
        "JPEG-lossy.dcm", "JPEG2000.dcm", "693_J2KI.dcm", "SC_rgb_jpeg_gdcm.dcm", "SC_jpeg_no_color_transform.dcm"}) {
    SCOPED_TRACE(name);
    TempDir tmp;
    const std::string file = kPydicomData + "/" + name;
    auto in = brickconv::open_dicom(brickconv::disk_files(), file, {});
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    const auto want = gdcm_reference_pixels(*tools, tmp, file);
    const auto got = convert_level0(**in, tmp);
    ASSERT_EQ(got.size(), want.size());
    EXPECT_TRUE(got == want) << "level-0 voxels differ from gdcmconv --raw + gdcmraw";
  }
  // The six MR files are one image: the same values whatever the transfer syntax.
  TempDir tmp;
  auto a = brickconv::open_dicom(brickconv::disk_files(), kPydicomData + "/MR_small.dcm", {});
  auto b = brickconv::open_dicom(brickconv::disk_files(), kPydicomData + "/MR_small_jp2klossless.dcm", {});
  ASSERT_TRUE(a.is_ok() && b.is_ok());
  EXPECT_TRUE(*read_volume(**a, 1) == *read_volume(**b, 1));
}

// RLE is decoded by the importer itself: checked against DCMTK's dcmdrle, an
// independent decoder (GDCM's own scrambles 16-bit colour RLE).
TEST(DicomRealFiles, RleMatchesDcmtk) {
  auto dcmdrle = find_tool({"dcmdrle"});
  auto tools = gdcm_tools();
  if (!std::filesystem::exists(kPydicomData) || !dcmdrle || !tools)
    GTEST_SKIP() << "pydicom's test files, dcmdrle or gdcmraw not installed (apt-get install python3-pydicom dcmtk "
                    "libgdcm-tools)";
  for (const char* name : {"MR_small_RLE.dcm", "rtdose_rle.dcm", "SC_rgb_rle.dcm", "SC_rgb_rle_16bit.dcm",
                           "SC_rgb_rle_32bit.dcm", "SC_rgb_rle_16bit_2frame.dcm"}) {
    SCOPED_TRACE(name);
    TempDir tmp;
    const std::string file = kPydicomData + "/" + name, plain = tmp.file("plain.dcm"), raw = tmp.file("pixels.raw");
    ASSERT_EQ(run_command("'" + *dcmdrle + "' '" + file + "' '" + plain + "'"), 0);
    ASSERT_EQ(run_command("'" + tools->raw + "' -i '" + plain + "' -o '" + raw + "' -t 7fe0,0010"), 0);
    auto in = brickconv::open_dicom(brickconv::disk_files(), file, {});
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    auto got = read_volume(**in, 1);
    ASSERT_TRUE(got.is_ok()) << got.status().message();
    auto want = read_file_bytes(raw);
    want.resize(std::min(want.size(), got->size()));  // dcmdrle pads odd lengths
    EXPECT_TRUE(*got == want) << "differs from dcmdrle's decoding";
  }
}

// pydicom's MR_small.dcm with 2.5 MB of zeros appended (as the GE file had):
// the same volume as the file itself, as GDCM's and DCMTK's tools read it.
TEST(DicomRealFiles, ZeroPaddingAfterPixelDataAsTheGeFileHad) {
  const std::string file = kPydicomData + "/MR_small.dcm";
  if (!std::filesystem::exists(file))
    GTEST_SKIP() << "pydicom's test files not installed (apt-get install python3-pydicom)";
  TempDir tmp;
  auto bytes = read_file_bytes(file);
  bytes.resize(bytes.size() + 2'500'000, std::byte{0});
  write_file(tmp.file("MR_padded.dcm"), bytes);
  // As the issue says of the GE file: GDCM's and DCMTK's dump tools read it without complaint.
  for (const auto& [tool, library] : {std::pair{"dcmdump", "DCMTK"}, std::pair{"gdcmdump", "GDCM"}}) {
    if (auto dump = find_tool({tool})) {
      EXPECT_EQ(run_command("'" + *dump + "' '" + tmp.file("MR_padded.dcm") + "'"), 0)
          << library << " refuses the padded file";
    }
  }
  auto plain = brickconv::open_dicom(brickconv::disk_files(), file, {});
  auto padded = brickconv::open_dicom(brickconv::disk_files(), tmp.file("MR_padded.dcm"), {});
  ASSERT_TRUE(plain.is_ok()) << plain.status().message();
  ASSERT_TRUE(padded.is_ok()) << padded.status().message();
  EXPECT_TRUE(*read_volume(**plain, 1) == *read_volume(**padded, 1));
}

// A multi-frame object without any frame geometry (secondary capture): frames
// in file order, with a warning.
TEST(DicomRealFiles, MultiFrameWithoutGeometryInFileOrder) {
  if (!std::filesystem::exists(kPydicomData))
    GTEST_SKIP() << "pydicom's test files not installed (apt-get install python3-pydicom)";
  auto in = brickconv::open_dicom(brickconv::disk_files(), kPydicomData + "/SC_rgb_rle_2frame.dcm", {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().dims, (brickfmt::Vec3u{100, 100, 2}));
  EXPECT_EQ((*in)->describe().components, 3u);
  EXPECT_NE(joined_warnings(**in).find("stacked in file order"), std::string::npos) << joined_warnings(**in);
}

TEST(DicomRealFiles, RtDoseMultiFrameGeometryAndScaling) {
  if (!std::filesystem::exists(kPydicomData))
    GTEST_SKIP() << "pydicom's test files not installed (apt-get install python3-pydicom)";
  auto in = brickconv::open_dicom(brickconv::disk_files(), kPydicomData + "/rtdose.dcm", {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const auto& d = (*in)->describe();
  EXPECT_EQ(d.dims, (brickfmt::Vec3u{10, 10, 15}));
  EXPECT_EQ(d.type, VoxelType::kU32);
  EXPECT_NE(meta(d, "rescale_slope"), "1");  // Dose Grid Scaling
  EXPECT_EQ(meta(d, "units"), "RELATIVE");   // its Dose Units
  EXPECT_EQ(meta(d, "dicom.slices"), "15");
  EXPECT_NE(meta(d, "rescale_slope"), "<missing rescale_slope>");
}

// A real CT series (5 files, 16x16, rescale -1024) in position order, compared
// file by file with gdcmraw; positions read independently from gdcmdump.
TEST(DicomRealFiles, RealCtSeriesInPositionOrderMatchesGdcmTools) {
  auto tools = gdcm_tools();
  auto dump = find_tool({"gdcmdump"});
  const std::string series = kPydicomData + "/dicomdirtests/98892001/CT5N";
  if (!std::filesystem::exists(series) || !tools || !dump)
    GTEST_SKIP()
        << "pydicom's test files or GDCM's tools not installed (apt-get install python3-pydicom libgdcm-tools)";
  TempDir tmp;
  std::vector<std::pair<double, std::string>> by_z;
  for (const auto& e : std::filesystem::directory_iterator(series)) {
    const std::string out = tmp.file("dump.txt");
    ASSERT_EQ(std::system(("'" + *dump + "' '" + e.path().string() + "' > '" + out + "'").c_str()), 0);
    const std::string text = as_text(read_file_bytes(out));
    const auto at = text.find("(0020,0032) DS [");
    ASSERT_NE(at, std::string::npos);
    const auto pos = nums([&] {
      std::string v = text.substr(at + 16, text.find(']', at) - at - 16);
      for (char& c : v) c = c == '\\' ? ' ' : c;
      return v;
    }());
    by_z.emplace_back(pos[2], e.path().string());  // Image Orientation is axial here: the normal is z
  }
  std::sort(by_z.begin(), by_z.end());
  std::vector<std::byte> want;
  for (const auto& [z, f] : by_z) {
    const auto px = gdcm_reference_pixels(*tools, tmp, f);
    want.insert(want.end(), px.begin(), px.end());
  }
  auto in = brickconv::open_dicom(brickconv::disk_files(), series, {});
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const auto& d = (*in)->describe();
  EXPECT_EQ(d.dims, (brickfmt::Vec3u{16, 16, 5}));
  EXPECT_NEAR(d.origin[2], by_z.front().first, 1e-4);
  EXPECT_EQ(meta(d, "rescale_intercept"), "-1024");
  const auto got = convert_level0(**in, tmp);
  EXPECT_TRUE(got == want) << "level-0 voxels differ from gdcmraw's, in position order";
}

// A directory tree of several studies and series (and DICOMDIR files, one of
// them malformed). The largest series is a radial MR acquisition whose slices
// have different orientations: refused, with the list to choose from; the
// real CT series is then picked with --series and matches the same series
// converted from its own directory.
TEST(DicomRealFiles, DirectoryOfManySeries) {
  const std::string root = kPydicomData + "/dicomdirtests";
  if (!std::filesystem::exists(root))
    GTEST_SKIP() << "pydicom's test files not installed (apt-get install python3-pydicom)";
  auto largest = brickconv::open_dicom(brickconv::disk_files(), root, {});
  ASSERT_FALSE(largest.is_ok());
  const std::string& m = largest.status().message();
  EXPECT_NE(m.find("a series must have one orientation"), std::string::npos) << m;
  EXPECT_NE(m.find("series number 700, MR, 16x16, 7 slices"), std::string::npos) << m;
  EXPECT_NE(m.find("choose another with --series"), std::string::npos) << m;
  EXPECT_NE(m.find("series number 5, CT, 16x16, 5 slices"), std::string::npos) << m;
  brickconv::ImportOptions o;
  o.series = "1.3.6.1.4.1.5962.1.1.0.0.0.1194734704.16302.0.6";  // CT5N
  auto ct = brickconv::open_dicom(brickconv::disk_files(), root, o);
  ASSERT_TRUE(ct.is_ok()) << ct.status().message();
  const std::string w = joined_warnings(**ct);
  EXPECT_NE(w.find("DICOMDIR-nooffset"), std::string::npos) << w;  // skipped as malformed
  auto alone = brickconv::open_dicom(brickconv::disk_files(), root + "/98892001/CT5N", {});
  ASSERT_TRUE(alone.is_ok()) << alone.status().message();
  EXPECT_EQ((*ct)->describe().dims, (*alone)->describe().dims);
  EXPECT_TRUE(*read_volume(**ct, 1) == *read_volume(**alone, 2));
}

}  // namespace
