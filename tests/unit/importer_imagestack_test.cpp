// The image-stack importer: PNG and TIFF slices written here with
// OpenImageIO, taken from a directory, a glob pattern or a list, in natural
// name order (s1 s2 s10); 8/16/32-bit integer and float, 1-4 channels (RGBA
// values as stored, not premultiplied); one multi-page TIFF; the errors (a
// slice of another size, channel count or type is named); damaged files; and
// slices made by oiiotool, compared value for value with oiiotool --dumpdata.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "fixtures_util.hpp"
#include "importers/importers.hpp"
#include "sci_fixtures.hpp"

namespace {

using brickfmt::ErrorCode;
using brickfmt::VoxelType;
using namespace brickfmt_test;
namespace fs = std::filesystem;

brickconv::OpenResult open_stack(const std::string& path, brickconv::ImportOptions o = {}) {
  return brickconv::open_imagestack(brickconv::disk_files(), path, o);
}

template <class T>
void write_image(const std::string& path, int w, int h, int nch, OIIO::TypeDesc type, const std::vector<T>& pixels) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out) << OIIO::geterror();
  OIIO::ImageSpec spec(w, h, nch, type);
  if (nch == 4) {
    spec.alpha_channel = 3;
    spec.attribute("oiio:UnassociatedAlpha", 1);  // store the colour as given, not divided by alpha
  }
  ASSERT_TRUE(out->open(path, spec)) << out->geterror();
  ASSERT_TRUE(out->write_image(type, pixels.data())) << out->geterror();
  ASSERT_TRUE(out->close());
}

// One multi-page TIFF, one page per slice of `pixels`.
template <class T>
void write_multipage(const std::string& path, int w, int h, int pages, OIIO::TypeDesc type,
                     const std::vector<T>& pixels) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out && out->supports("multiimage"));
  std::vector<OIIO::ImageSpec> specs(static_cast<std::size_t>(pages), OIIO::ImageSpec(w, h, 1, type));
  ASSERT_TRUE(out->open(path, pages, specs.data())) << out->geterror();
  for (int p = 0; p < pages; ++p) {
    if (p > 0) {
      ASSERT_TRUE(out->open(path, specs[static_cast<std::size_t>(p)], OIIO::ImageOutput::AppendSubimage));
    }
    ASSERT_TRUE(out->write_image(type, pixels.data() + static_cast<std::size_t>(p) * w * h)) << out->geterror();
  }
  ASSERT_TRUE(out->close());
}

template <class T>
std::vector<T> slice_of(const std::vector<T>& all, std::size_t z, std::size_t n) {
  return {all.begin() + static_cast<std::ptrdiff_t>(z * n), all.begin() + static_cast<std::ptrdiff_t>((z + 1) * n)};
}

constexpr int kW = 7, kH = 5;

TEST(ImporterImageStack, PngSlicesInNaturalOrderFromDirectoryGlobAndList) {
  TempDir dir;
  const std::size_t n = kW * kH;
  const std::vector<int> numbers{1, 2, 3, 10, 11, 20, 100};  // names s1 s2 s3 s10 s11 s20 s100
  const auto values = test_values<std::uint8_t>(n * numbers.size());
  std::vector<std::string> files;
  for (std::size_t z = 0; z < numbers.size(); ++z) {
    files.push_back(dir.file("s" + std::to_string(numbers[z]) + ".png"));
    write_image(files.back(), kW, kH, 1, OIIO::TypeDesc::UINT8, slice_of(values, z, n));
  }
  const auto expected = native_bytes(values);
  // The directory.
  auto in = open_stack(dir.path().string());
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const auto& d = (*in)->describe();
  EXPECT_EQ(d.dims, (brickfmt::Vec3u{kW, kH, numbers.size()}));
  EXPECT_EQ(d.type, VoxelType::kU8);
  EXPECT_EQ(d.components, 1u);
  EXPECT_EQ(meta(d, "source_format"), "imagestack");
  EXPECT_EQ(meta(d, "image.format"), "png");
  EXPECT_EQ(meta(d, "image.stack"), "directory");
  EXPECT_EQ(meta(d, "image.files"), "7");
  EXPECT_EQ((*in)->format_name(), "imagestack");
  expect_volume([&] { return open_stack(dir.path().string()); }, expected);
  // A glob pattern (as the shell would pass it quoted).
  expect_volume([&] { return open_stack(dir.file("s*.png")); }, expected);
  // A list in the shell's (lexicographic) order, and reversed.
  std::vector<std::string> lex = files;
  std::sort(lex.begin(), lex.end());
  ASSERT_NE(lex, files);
  for (auto list : {lex, std::vector<std::string>(files.rbegin(), files.rend())}) {
    brickconv::ImportOptions o;
    o.more_inputs.assign(list.begin() + 1, list.end());
    expect_volume([&] { return open_stack(list[0], o); }, expected);
  }
  // And through the registry, without --format.
  for (const std::string& p : {dir.path().string(), dir.file("s*.png")}) {
    auto r = brickconv::open_volume(p, "", {});
    ASSERT_TRUE(r.is_ok()) << r.status().message();
    EXPECT_EQ((*r)->format_name(), "imagestack");
  }
  brickconv::ImportOptions o;
  o.more_inputs = {files[1]};
  auto r = brickconv::open_volume(files[0], "", o);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ((*r)->describe().dims[2], 2u);
}

TEST(ImporterImageStack, Tiff16BitAndOtherTypes) {
  TempDir dir;
  const std::size_t n = kW * kH, nz = 4;
  {
    auto values = test_values<std::uint16_t>(n * nz);
    values[0] = 65535;
    values[1] = 0;
    const fs::path sub = dir.path() / "u16";
    fs::create_directories(sub);
    for (std::size_t z = 0; z < nz; ++z) {
      char name[32];
      std::snprintf(name, sizeof name, "img_%03zu.tif", z + 1);
      write_image((sub / name).string(), kW, kH, 1, OIIO::TypeDesc::UINT16, slice_of(values, z, n));
    }
    auto in = open_stack(sub.string());
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    EXPECT_EQ((*in)->describe().type, VoxelType::kU16);
    EXPECT_EQ(meta((*in)->describe(), "image.format"), "tiff");
    EXPECT_EQ(meta((*in)->describe(), "original_byte_order"), "little");
    expect_volume([&] { return open_stack(sub.string()); }, native_bytes(values));
  }
  auto check = [&](const char* name, OIIO::TypeDesc t, VoxelType expect, auto tag) {
    using T = decltype(tag);
    SCOPED_TRACE(name);
    const auto values = test_values<T>(n * nz, 7);
    const fs::path sub = dir.path() / name;
    fs::create_directories(sub);
    for (std::size_t z = 0; z < nz; ++z)
      write_image((sub / ("z" + std::to_string(z) + ".tif")).string(), kW, kH, 1, t, slice_of(values, z, n));
    auto in = open_stack(sub.string());
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    EXPECT_EQ((*in)->describe().type, expect);
    expect_volume([&] { return open_stack(sub.string()); }, native_bytes(values));
  };
  check("i16", OIIO::TypeDesc::INT16, VoxelType::kI16, std::int16_t{});
  check("u32", OIIO::TypeDesc::UINT32, VoxelType::kU32, std::uint32_t{});
  check("i32", OIIO::TypeDesc::INT32, VoxelType::kI32, std::int32_t{});
  check("f32", OIIO::TypeDesc::FLOAT, VoxelType::kF32, float{});
  check("i8", OIIO::TypeDesc::INT8, VoxelType::kI8, std::int8_t{});
}

TEST(ImporterImageStack, OneMultiPageTiff) {
  TempDir dir;
  const std::size_t n = kW * kH;
  const int pages = 6;
  const auto values = test_values<std::uint16_t>(n * pages);
  const std::string path = dir.file("stack.tif");
  write_multipage(path, kW, kH, pages, OIIO::TypeDesc::UINT16, values);
  auto in = open_stack(path);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().dims, (brickfmt::Vec3u{kW, kH, pages}));
  EXPECT_EQ(meta((*in)->describe(), "image.pages"), "6");
  EXPECT_EQ(meta((*in)->describe(), "image.stack"), "file");
  expect_volume([&] { return open_stack(path); }, native_bytes(values));
  auto r = brickconv::open_volume(path, "", {});  // detected
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ((*r)->format_name(), "imagestack");
}

TEST(ImporterImageStack, RgbAndRgbaValuesAsStored) {
  TempDir dir;
  const std::size_t n = kW * kH, nz = 3;
  {
    const auto rgb = test_values<std::uint8_t>(n * nz * 3);
    for (std::size_t z = 0; z < nz; ++z)
      write_image(dir.file("rgb" + std::to_string(z) + ".png"), kW, kH, 3, OIIO::TypeDesc::UINT8,
                  slice_of(rgb, z, n * 3));
    auto in = open_stack(dir.file("rgb*.png"));
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    EXPECT_EQ((*in)->describe().components, 3u);
    EXPECT_EQ(meta((*in)->describe(), "image.channels"), "R,G,B");
    expect_volume([&] { return open_stack(dir.file("rgb*.png")); }, native_bytes(rgb));
  }
  {
    auto rgba = test_values<std::uint16_t>(n * nz * 4, 3);
    rgba[3] = 0;  // transparent pixel with colour: must not be premultiplied away
    rgba[0] = 60000;
    for (std::size_t z = 0; z < nz; ++z)
      write_image(dir.file("rgba" + std::to_string(z) + ".png"), kW, kH, 4, OIIO::TypeDesc::UINT16,
                  slice_of(rgba, z, n * 4));
    auto in = open_stack(dir.file("rgba*.png"));
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    EXPECT_EQ((*in)->describe().components, 4u);
    EXPECT_EQ((*in)->describe().type, VoxelType::kU16);
    expect_volume([&] { return open_stack(dir.file("rgba*.png")); }, native_bytes(rgba));
  }
}

TEST(ImporterImageStack, MismatchedSliceIsNamed) {
  TempDir dir;
  struct Case {
    const char* name;
    int w, h, nch;
    OIIO::TypeDesc type;
    const char* needle;
  };
  for (const Case& c :
       {Case{"size", 7, 6, 1, OIIO::TypeDesc::UINT8, "is 7x6 with 1 channel of uint8, but the first slice"},
        Case{"channels", 7, 5, 3, OIIO::TypeDesc::UINT8, "7x5 with 3 channels of uint8"},
        Case{"type", 7, 5, 1, OIIO::TypeDesc::UINT16, "7x5 with 1 channel of uint16"}}) {
    SCOPED_TRACE(c.name);
    const fs::path sub = dir.path() / c.name;
    fs::create_directories(sub);
    const std::vector<std::uint8_t> ok(kW * kH, 9);
    write_image((sub / "s1.png").string(), kW, kH, 1, OIIO::TypeDesc::UINT8, ok);
    write_image((sub / "s2.png").string(), kW, kH, 1, OIIO::TypeDesc::UINT8, ok);
    std::vector<std::uint16_t> odd(static_cast<std::size_t>(c.w * c.h * c.nch), 3);
    write_image((sub / "s10.png").string(), c.w, c.h, c.nch, c.type, odd);
    write_image((sub / "s11.png").string(), c.w, c.h, c.nch, c.type, odd);  // a second offender, not named
    auto r = open_stack(sub.string());
    ASSERT_FALSE(r.is_ok());
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
    const std::string& m = r.status().message();
    EXPECT_NE(m.find("s10.png"), std::string::npos) << m;
    EXPECT_EQ(m.find("s11.png"), std::string::npos) << m;
    EXPECT_NE(m.find(c.needle), std::string::npos) << m;
    EXPECT_NE(m.find("s1.png' is 7x5 with 1 channel of uint8"), std::string::npos) << m;
  }
}

TEST(ImporterImageStack, ErrorsNameTheFileAndTheProblem) {
  TempDir dir;
  const std::vector<std::uint8_t> px(kW * kH, 1);
  fs::create_directories(dir.path() / "empty");
  fs::create_directories(dir.path() / "texts");
  write_text(dir.file("texts/readme.txt"), "no images here");
  write_image(dir.file("a1.png"), kW, kH, 1, OIIO::TypeDesc::UINT8, px);
  write_text(dir.file("broken.png"), "not a png at all, just some text that is long enough");
  struct Case {
    std::string path;
    std::vector<std::string> more;
    ErrorCode code;
    std::string needle;
  };
  const std::vector<Case> cases{
      {dir.file("empty"), {}, ErrorCode::kInvalidArgument, "holds no image files"},
      {dir.file("texts"), {}, ErrorCode::kInvalidArgument, "holds no image files"},
      {dir.file("nothing*.png"), {}, ErrorCode::kInvalidArgument, "no files match"},
      {dir.file("a1.png"), {dir.file("a2.png")}, ErrorCode::kIo, "a2.png"},
      {dir.file("a1.png"), {dir.file("a1.png")}, ErrorCode::kInvalidArgument, "given twice"},
      {dir.file("broken.png"), {}, ErrorCode::kCorrupt, "cannot read image"},
      {dir.file("missing.tif"), {}, ErrorCode::kIo, "missing.tif"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.path);
    brickconv::ImportOptions o;
    o.more_inputs = c.more;
    auto r = open_stack(c.path, o);
    ASSERT_FALSE(r.is_ok());
    EXPECT_EQ(r.status().code(), c.code) << r.status().message();
    EXPECT_NE(r.status().message().find(c.needle), std::string::npos) << r.status().message();
  }
  // Several inputs for a one-file format.
  brickconv::ImportOptions o;
  o.more_inputs = {dir.file("a1.png")};
  write_text(dir.file("x.nrrd"), "NRRD0004\ntype: uint8\ndimension: 1\nsizes: 1\nencoding: raw\n\nx");
  auto r = brickconv::open_volume(dir.file("x.nrrd"), "", o);
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("several inputs"), std::string::npos) << r.status().message();
}

TEST(ImporterImageStack, OtherFilesInTheDirectoryAreSkippedWithAWarning) {
  TempDir dir;
  const auto values = test_values<std::uint8_t>(kW * kH * 2);
  write_image(dir.file("s1.png"), kW, kH, 1, OIIO::TypeDesc::UINT8, slice_of(values, 0, kW * kH));
  write_image(dir.file("s2.png"), kW, kH, 1, OIIO::TypeDesc::UINT8, slice_of(values, 1, kW * kH));
  write_text(dir.file("notes.txt"), "acquisition notes");
  write_text(dir.file(".hidden.png"), "ignored without a word");
  auto in = open_stack(dir.path().string());
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  ASSERT_EQ((*in)->warnings().size(), 1u);
  EXPECT_NE((*in)->warnings()[0].find("skipped 1 file(s) that are not images (notes.txt)"), std::string::npos)
      << (*in)->warnings()[0];
  expect_volume([&] { return open_stack(dir.path().string()); }, native_bytes(values));
}

TEST(ImporterImageStack, ImageJTiffGivesSpacing) {
  TempDir dir;
  const std::string path = dir.file("ij.tif");
  const std::vector<std::uint8_t> px(kW * kH * 2, 5);
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out);
  OIIO::ImageSpec spec(kW, kH, 1, OIIO::TypeDesc::UINT8);
  spec.attribute("ImageDescription", "ImageJ=1.53t\nimages=2\nslices=2\nunit=micron\nspacing=2.5\n");
  spec.attribute("XResolution", 4.0f);  // pixels per unit (OpenImageIO's TIFF writer keeps pixels square)
  spec.attribute("YResolution", 4.0f);
  spec.attribute("ResolutionUnit", "none");
  std::vector<OIIO::ImageSpec> specs(2, spec);
  ASSERT_TRUE(out->open(path, 2, specs.data()));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
  ASSERT_TRUE(out->open(path, spec, OIIO::ImageOutput::AppendSubimage));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data() + kW * kH));
  ASSERT_TRUE(out->close());
  auto in = open_stack(path);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().spacing, (brickfmt::Vec3d{0.25, 0.25, 2.5}));
  EXPECT_EQ(meta((*in)->describe(), "spatial_units"), "um");
}

TEST(ImporterImageStack, TruncatedAndGarbledFilesGiveErrors) {
  TempDir dir;
  const auto values = test_values<std::uint16_t>(31 * 17 * 3);
  write_image(dir.file("good.png"), 31, 17, 3, OIIO::TypeDesc::UINT16, values);
  write_multipage(dir.file("good.tif"), 31, 17, 3, OIIO::TypeDesc::UINT16, values);
  for (const char* name : {"png", "tif"}) {
    SCOPED_TRACE(name);
    const auto bytes = read_file_bytes(dir.file(std::string("good.") + name));
    fuzz_file(
        bytes, dir.file(std::string("bad.") + name), 150, [](const std::string& p) { return open_stack(p); },
        native_bytes(values));
  }
}

// --- slices made by oiiotool ------------------------------------------------------------

// oiiotool --dumpdata prints "Pixel (x, y): v0 v1 ... (normalised ...)": the stored values.
std::optional<std::vector<double>> dumpdata(const std::string& oiiotool, const std::string& path) {
  auto text = capture(oiiotool + " --dumpdata " + path);
  if (!text) return std::nullopt;
  std::vector<double> v;
  std::istringstream lines(*text);
  for (std::string line; std::getline(lines, line);) {
    const auto colon = line.find("):");
    if (line.find("Pixel (") == std::string::npos || colon == std::string::npos) continue;
    auto rest = line.substr(colon + 2);
    rest = rest.substr(0, rest.find('('));
    for (double x : numbers_in(rest)) v.push_back(x);
  }
  return v;
}

TEST(ImporterImageStack, SlicesFromOiiotoolMatchItsDumpValueForValue) {
  const auto oiiotool = find_tool({"oiiotool"});
  if (!oiiotool) GTEST_SKIP() << "oiiotool not installed (apt-get install openimageio-tools)";
  TempDir dir;
  const std::vector<std::string> patterns{
      "fill:topleft=0,0,0:topright=1,0,0:bottomleft=0,1,0:bottomright=1,1,1",
      "checker:width=2:height=3:color1=0.1,0.2,0.3:color2=0.9,0.5,0.7",
      "noise:type=uniform:min=0:max=1:seed=7",
  };
  std::vector<std::string> slices;
  for (std::size_t z = 0; z < patterns.size(); ++z) {
    // Natural order must put p2 before p10.
    const std::string name = dir.file("p" + std::to_string(z == 0 ? 1 : z == 1 ? 2 : 10) + ".tif");
    ASSERT_EQ(run_command(*oiiotool + " --pattern " + patterns[z] + " 13x9 3 -d uint16 -o " + name), 0) << name;
    slices.push_back(name);
  }
  const std::string multi = dir.file("multi.tif");
  ASSERT_EQ(run_command(*oiiotool + " " + slices[0] + " " + slices[1] + " " + slices[2] + " --siappendall -o " + multi),
            0);
  std::vector<double> ref;
  for (const auto& s : slices) {
    auto v = dumpdata(*oiiotool, s);
    ASSERT_TRUE(v.has_value()) << s;
    ASSERT_EQ(v->size(), 13u * 9u * 3u) << s;
    ref.insert(ref.end(), v->begin(), v->end());
  }
  for (const std::string& input : {dir.file("p*.tif"), multi}) {
    SCOPED_TRACE(input);
    auto in = open_stack(input);
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    EXPECT_EQ((*in)->describe().dims, (brickfmt::Vec3u{13, 9, 3}));
    EXPECT_EQ((*in)->describe().components, 3u);
    const auto level0 = values_of<std::uint16_t>(level0_via_brick(**in, dir.file("o.brick")));
    ASSERT_EQ(level0.size(), ref.size());
    for (std::size_t i = 0; i < ref.size(); ++i) EXPECT_EQ(level0[i], ref[i]) << "value " << i;
  }
}

}  // namespace
