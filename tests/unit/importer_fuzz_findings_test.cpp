// One named regression test per finding of the importer fuzz targets
// (fuzz/fuzz_import_*.cpp, fuzz/README.md), each fed bytes of the kind that showed
// it, through the same entry points: open_volume_in_memory, then read_every_slab.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <vector>

#include "fixtures_util.hpp"
#include "netcdf_fixtures.hpp"
#include "volume_input.hpp"

namespace {

using namespace brickfmt_test;

// Under a sanitizer, glibc's heap counts and address-space limits mean nothing
// (its allocator and shadow memory are its own); its leak check covers the first case.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

bool import_all(std::string_view format, const std::vector<std::byte>& bytes) {
  auto in = brickconv::open_volume_in_memory(format, bytes, {});
  return in && brickconv::read_every_slab(**in, 1 << 20).is_ok();
}

// Opening `bytes` as `format` gives kCorrupt, with `text` in its message.
void expect_corrupt(std::string_view format, const std::vector<std::byte>& bytes, std::string_view text) {
  auto in = brickconv::open_volume_in_memory(format, bytes, {});
  ASSERT_FALSE(in);
  EXPECT_EQ(in.status().code(), brickfmt::ErrorCode::kCorrupt);
  EXPECT_NE(in.status().message().find(text), std::string::npos) << in.status().message();
}

// Little-endian numbers in a file's bytes, and where a signature first is (npos: nowhere).
std::uint64_t get_le(const std::vector<std::byte>& b, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= std::to_integer<std::uint64_t>(b.at(at + i)) << (8 * i);
  return v;
}
void put_le(std::vector<std::byte>& b, std::size_t at, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) b.at(at + i) = static_cast<std::byte>((v >> (8 * i)) & 0xff);
}
std::size_t find_text(const std::vector<std::byte>& b, std::string_view text) {
  const auto* t = reinterpret_cast<const std::byte*>(text.data());
  const auto it = std::search(b.begin(), b.end(), t, t + text.size());
  return it == b.end() ? std::string::npos : static_cast<std::size_t>(it - b.begin());
}

std::vector<std::byte> small_hdf5(const TempDir& dir) {
  const std::string path = dir.file("vol.h5");
  const hsize_t dims[3] = {3, 4, 5};
  std::vector<std::int32_t> v(3 * 4 * 5);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::int32_t>(i);
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hid_t space = H5Screate_simple(3, dims, nullptr);
  hid_t d = H5Dcreate2(f, "vol", H5T_STD_I32BE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_GE(H5Dwrite(d, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  H5Dclose(d);
  H5Sclose(space);
  H5Fclose(f);
  return read_file_bytes(path);
}

// import_hdf5, on its first seed: LeakSanitizer after every input, 72 bytes from
// H5LTopen_file_image, whose hdf5_hl 1.10 never frees the user data it allocates for
// DONT_COPY | DONT_RELEASE. The importer now opens file images with callbacks of its
// own (hdf5_objects.hpp: open_file_image). Here: glibc's heap in use across many opens.
TEST(ImporterFuzzFindings, Hdf5InMemoryOpenLeavesNothingAllocated) {
  if (kSanitized) GTEST_SKIP() << "glibc's heap counts mean nothing under a sanitizer (its leak check runs instead)";
  TempDir dir;
  const auto bytes = small_hdf5(dir);
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(import_all("hdf5", bytes));  // HDF5's free lists fill up
  const std::size_t before = mallinfo2().uordblks;
  constexpr int kOpens = 1000;
  for (int i = 0; i < kOpens; ++i) ASSERT_TRUE(import_all("hdf5", bytes));
  const std::size_t after = mallinfo2().uordblks;
  const long grown = static_cast<long>(after) - static_cast<long>(before);
  EXPECT_LT(grown, kOpens * 72 / 4) << kOpens << " in-memory opens left " << grown << " more bytes allocated";
}

std::vector<std::byte> small_tiff(const TempDir& dir, const char* name, OIIO::TypeDesc type, int pages, int width = 5) {
  const std::string path = dir.file(name);
  auto out = OIIO::ImageOutput::create(path);
  EXPECT_TRUE(out) << OIIO::geterror();
  if (!out) return {};
  const OIIO::ImageSpec spec(width, 4, 1, type);
  const std::vector<float> pixels(static_cast<std::size_t>(width) * 4, 0.25f);
  for (int p = 0; p < pages; ++p) {
    EXPECT_TRUE(out->open(path, spec, p == 0 ? OIIO::ImageOutput::Create : OIIO::ImageOutput::AppendSubimage));
    EXPECT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()));
  }
  EXPECT_TRUE(out->close());
  return read_file_bytes(path);
}

std::size_t address_space_bytes() {
  unsigned long pages = 0;
  if (FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%lu", &pages) != 1) pages = 0;
    std::fclose(f);
  }
  return pages * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

// In a child process (EXPECT_EXIT): exits 0 when both stacks read with 32 MiB of
// address space beyond what the process holds now, 1 when not.
[[noreturn]] void read_stacks_with_little_memory(const std::vector<std::byte>& a, const std::vector<std::byte>& b) {
  const rlimit limit{address_space_bytes() + (std::size_t{32} << 20), RLIM_INFINITY};
  if (::setrlimit(RLIMIT_AS, &limit) != 0) std::_Exit(2);
  std::_Exit(import_all("imagestack", a) && import_all("imagestack", b) ? 0 : 1);
}

// import_imagestack, on every seed: 64 MiB allocated at once to read a 5 x 4 slice.
// OpenImageIO 2.4's read_image, asked for a pixel type (even the stored one), converts
// through a buffer of 64 MiB a call, or of RowsPerStrip scanlines (a number from the
// file) where that is more; the importer now reads pixels as stored and converts them
// itself (half to float here). Here: a child process reads both stacks again with
// 32 MiB of address space to spare.
TEST(ImporterFuzzFindingsDeathTest, ImageStackReadsSlicesWithoutAConversionBuffer) {
  if (kSanitized) GTEST_SKIP() << "address-space limits and sanitizers' shadow memory do not mix";
  GTEST_FLAG_SET(death_test_style, "threadsafe");  // OpenImageIO's threads: the child starts afresh
  TempDir dir;
  const auto u16 = small_tiff(dir, "u16.tif", OIIO::TypeDesc::UINT16, 3);
  const auto half = small_tiff(dir, "half.tif", OIIO::TypeDesc::HALF, 2);
  ASSERT_TRUE(import_all("imagestack", u16));
  ASSERT_TRUE(import_all("imagestack", half));  // OpenImageIO's plugins and threads start before the limit
  EXPECT_EXIT(read_stacks_with_little_memory(u16, half), ::testing::ExitedWithCode(0), "");
}

// An explicit VR little-endian element: tag, VR, then a 2-byte length, or (for the
// long VRs used here) 2 reserved bytes and a 4-byte length.
std::vector<std::byte> dicom_element(std::uint16_t group, std::uint16_t element, const char* vr,
                                     const std::vector<std::byte>& value) {
  const bool long_vr = std::string_view(vr) == "SQ" || std::string_view(vr) == "OW";
  std::vector<std::byte> b;
  auto put = [&](std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) b.push_back(static_cast<std::byte>((v >> (8 * i)) & 0xff));
  };
  put(group, 2);
  put(element, 2);
  b.push_back(static_cast<std::byte>(vr[0]));
  b.push_back(static_cast<std::byte>(vr[1]));
  if (long_vr) put(0, 2);
  put(value.size(), long_vr ? 4 : 2);
  b.insert(b.end(), value.begin(), value.end());
  return b;
}

// import_dicom, 2 minutes in: an abort in GDCM (gdcmFileMetaInformation.cxx:420,
// assert(0 && "Should not happen")) reading a File Meta element whose VR is SQ. The
// importer's structure walk (dicom_structure.cpp), which runs before GDCM sees a
// file, now refuses a sequence in the File Meta Information. The fuzzer's input cut
// down to what matters: (0002,0001) with VR SQ, then a Pixel Data element.
TEST(ImporterFuzzFindings, DicomFileMetaSequenceIsAnErrorNotAnAbort) {
  const std::vector<std::byte> rest =
      concat({dicom_element(0x0002, 0x0001, "SQ", {std::byte{0}, std::byte{1}}),
              dicom_element(0x0002, 0x0010, "UI", text_bytes(std::string("1.2.840.10008.1.2.1\0", 20)))});
  const std::uint32_t n = static_cast<std::uint32_t>(rest.size());
  const std::vector<std::byte> length{std::byte(n & 0xff), std::byte((n >> 8) & 0xff), std::byte(n >> 16),
                                      std::byte(n >> 24)};
  const std::vector<std::byte> file =
      concat({std::vector<std::byte>(128), text_bytes("DICM"), dicom_element(0x0002, 0x0000, "UL", length), rest,
              dicom_element(0x7fe0, 0x0010, "OW", {std::byte{0}, std::byte{0}})});
  ASSERT_EQ(file.size(), 200u);
  expect_corrupt("dicom", file, "(0002,0001) is a sequence");
}

// import_nrrd, third run: UndefinedBehaviorSanitizer, a reference to element 0 of an empty
// vector in describe_volume: "space directions:" with nothing after it parsed as a list of
// no vectors, which the per-axis count check took for the field's absence. An empty
// value is now refused where it is parsed.
TEST(ImporterFuzzFindings, NrrdEmptySpaceDirectionsIsAnError) {
  const std::string header =
      "NRRD0005\ntype: float\ndimension: 3\nsizes: 5 4 3\nspace directions: \nencoding: raw\nendian: little\n\n";
  const auto bytes = concat({text_bytes(header), std::vector<std::byte>(5 * 4 * 3 * 4)});
  expect_corrupt("nrrd", bytes, "space directions: expected (x,y,z) vectors or none");
}

// import_netcdf, second run: a hang (libFuzzer's 60 s timeout) in HDF5 1.10's global heap
// decoder (H5HG__cache_heap_deserialize, under nc_inq_varndims) on a netCDF-4 file whose
// heap collection holds a free-space object of 0 bytes: the decoder's cursor never moves.
// The importers now walk every heap collection before HDF5 does (hdf5_global_heaps.hpp).
// The same damage, made here in a file NetCDF-C writes (its dimension lists are a heap).
TEST(ImporterFuzzFindings, NetcdfHeapWithEmptyFreeSpaceIsAnErrorNotAHang) {
  TempDir dir;
  write_netcdf_zyx(dir.file("v.nc"), NC_NETCDF4, NC_FLOAT, std::vector<float>(3 * 4 * 5, 1.5f), {3, 4, 5});
  auto bytes = read_file_bytes(dir.file("v.nc"));
  ASSERT_TRUE(import_all("netcdf", bytes));
  const std::size_t heap = find_text(bytes, "GCOL");
  ASSERT_NE(heap, std::string::npos) << "NetCDF-C wrote no global heap";
  // Objects follow the 16-byte header: index, references, reserved, size; data padded to 8.
  const std::size_t end = heap + get_le(bytes, heap + 8, 8);
  std::size_t object = heap + 16;
  while (object + 16 <= end && get_le(bytes, object, 2) != 0) object += 16 + (get_le(bytes, object + 8, 8) + 7) / 8 * 8;
  ASSERT_LE(object + 16, end) << "the heap has no free space";
  put_le(bytes, object + 8, 0, 8);
  expect_corrupt("netcdf", bytes, "free space of 0 bytes");
}

// import_hdf5, second run: malloc(1476395119) in HDF5 1.10 (H5HL_protect) for a local heap
// of a 6875-byte file whose heap prefix claims 1476395119 bytes of data; the importers
// now check every local heap's size against the file first (hdf5_global_heaps.hpp).
TEST(ImporterFuzzFindings, Hdf5LocalHeapLargerThanTheFileIsAnErrorNotAnAllocation) {
  TempDir dir;
  auto bytes = small_hdf5(dir);
  const std::size_t heap = find_text(bytes, "HEAP");
  ASSERT_NE(heap, std::string::npos) << "HDF5 wrote no local heap";
  put_le(bytes, heap + 8, 1476395119, 8);  // the fuzzer's size
  expect_corrupt("hdf5", bytes, "claims 1476395119 bytes");
}

// The heap check finds prefixes by their signature, so the same four letters in data must
// not make a valid file corrupt: a "HEAP" whose data segment's address is outside the file,
// or a "GCOL" larger than the rest of the file, is not a heap HDF5 could be pointed at (here
// after the file's end of data, where HDF5 never looks).
TEST(ImporterFuzzFindings, Hdf5SignaturesInDataAreNotHeaps) {
  TempDir dir;
  auto bytes = small_hdf5(dir);
  ASSERT_TRUE(import_all("hdf5", bytes));
  for (const char* signature : {"HEAP", "GCOL"}) {
    const std::size_t at = bytes.size();
    bytes.resize(at + 40, std::byte{0xff});  // sizes and addresses far beyond the file
    std::memcpy(bytes.data() + at, signature, 4);
    bytes[at + 4] = std::byte{std::strcmp(signature, "HEAP") == 0 ? 0 : 1};  // the version each has
  }
  EXPECT_TRUE(import_all("hdf5", bytes));
}

// HDF5 skips a heap prefix's reserved bytes, so the check must too: the local heap of the
// finding above with its reserved bytes changed is still refused before HDF5 allocates.
TEST(ImporterFuzzFindings, Hdf5LocalHeapReservedBytesDoNotHideItsSize) {
  TempDir dir;
  auto bytes = small_hdf5(dir);
  const std::size_t heap = find_text(bytes, "HEAP");
  ASSERT_NE(heap, std::string::npos) << "HDF5 wrote no local heap";
  bytes[heap + 5] = std::byte{0x2a};
  put_le(bytes, heap + 8, 1476395119, 8);
  expect_corrupt("hdf5", bytes, "claims 1476395119 bytes");
}

// import_imagestack, second run: new[7180801020] in OpenImageIO 2.4 (TIFFInput::read_native_scanlines)
// for a 65535 x 4 page whose RowsPerStrip is 27393: OpenImageIO allocates whole strips of
// that many rows. The importer now refuses a strip far longer than its image (above 4
// slices and 16 MiB) before reading. Here: a 200 x 4 page with RowsPerStrip 65535.
TEST(ImporterFuzzFindings, ImageStackStripFarLongerThanItsImageIsRefused) {
  TempDir dir;
  auto bytes = small_tiff(dir, "s.tif", OIIO::TypeDesc::UINT16, 1, 200);
  ASSERT_TRUE(import_all("imagestack", bytes));
  ASSERT_EQ(get_le(bytes, 0, 2), 0x4949u) << "OpenImageIO wrote a big-endian TIFF";
  const std::size_t ifd = get_le(bytes, 4, 4);
  bool patched = false;
  for (std::size_t i = 0, n = get_le(bytes, ifd, 2); i < n; ++i) {
    const std::size_t entry = ifd + 2 + 12 * i;
    if (get_le(bytes, entry, 2) != 278) continue;  // RowsPerStrip, a SHORT or a LONG
    const bool is_short = get_le(bytes, entry + 2, 2) == 3;
    put_le(bytes, entry + 8, 65535, is_short ? 2 : 4);  // strips of 65535 rows of 400 bytes: 26 MB
    patched = true;
  }
  ASSERT_TRUE(patched) << "no RowsPerStrip tag";
  auto in = brickconv::open_volume_in_memory("imagestack", bytes, {});
  ASSERT_TRUE(in) << in.status().message();
  const brickfmt::Status s = brickconv::read_every_slab(**in, 1 << 20);
  EXPECT_EQ(s.code(), brickfmt::ErrorCode::kUnsupported) << s.message();
  EXPECT_NE(s.message().find("RowsPerStrip"), std::string::npos) << s.message();
}

}  // namespace
