// The streaming writer (brickfmt/stream.h): its files equal build_file's on the same bytes
// with brick-convert's settings and provenance, however the bytes are put; every misuse
// and failure gives one clear status and leaves no file; the series manifest is exact.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "brickfmt/reader.hpp"
#include "brickfmt/series.hpp"
#include "brickfmt/stream.h"
#include "memory_source.hpp"
#include "stream/json_text.hpp"
#include "stream/step_pattern.hpp"
#include "stream/stream_settings.hpp"

namespace brickfmt {
namespace {

using testing::MemorySource;
using testing::TempDir;

std::vector<std::byte> file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> c((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::byte> b(c.size());
  std::memcpy(b.data(), c.data(), c.size());
  return b;
}

std::vector<std::byte> field(const Vec3u& dims, std::size_t voxel_bytes, std::uint32_t seed) {
  std::vector<std::byte> v(product(dims) * voxel_bytes);
  std::mt19937 rng(seed);
  for (std::size_t i = 0; i < v.size(); ++i) {
    v[i] = static_cast<std::byte>((i / voxel_bytes % 97) * 2 + (rng() % 3) * (i % voxel_bytes == 0));
  }
  return v;
}

// What brick-convert builds from a raw dump of `data` with these stream options.
std::vector<std::byte> converted(const VolumeDesc& volume, const std::vector<std::byte>& data,
                                 const std::string& options, const std::string& path) {
  detail::StreamSettings s;
  EXPECT_TRUE(detail::parse_stream_settings(s, options).is_ok());
  auto opt = detail::to_build_options(s);
  EXPECT_TRUE(opt.is_ok());
  VolumeDesc desc = volume;
  desc.metadata = detail::raw_dump_metadata();
  MemorySource src(desc, data);
  auto r = build_file(src, *opt, path);
  EXPECT_TRUE(r.is_ok()) << r.status().message();
  return file_bytes(path);
}

struct Stream {
  brickfmt_stream* s = nullptr;
  ~Stream() { brickfmt_stream_close(s); }
};

int open_stream(Stream& st, const std::string& pattern, const brickfmt_volume& vol, const std::string& options) {
  brickfmt_stream_options* o = brickfmt_stream_options_new();
  int rc = brickfmt_stream_options_parse(o, options.c_str());
  if (rc == BRICKFMT_OK) rc = brickfmt_stream_open(pattern.c_str(), &vol, o, &st.s);
  brickfmt_stream_options_free(o);
  return rc;
}

TEST(StreamWriter, FilesEqualTheBuilderOnTheSameBytesHoweverTheyArePut) {
  TempDir dir;
  const brickfmt_volume vol{{37, 23, 29}, BRICKFMT_U16, 2, {0.5, 0.5, 1.25}, {1, 2, 3}};
  const VolumeDesc desc{{37, 23, 29}, VoxelType::kU16, 2, {0.5, 0.5, 1.25}, {1, 2, 3}, {}};
  const std::string options = "brick=16,16,8;ghost=2;codec=zstd:3;layout=morton;threads=2";
  Stream st;
  ASSERT_EQ(open_stream(st, dir.file("s_%03d.brick"), vol, options), BRICKFMT_OK) << brickfmt_stream_last_error();
  const std::uint64_t plane = 37 * 23 * 4;
  std::vector<std::vector<std::byte>> steps;
  for (int t = 0; t < 4; ++t) {
    steps.push_back(field(desc.dims, 4, t));
    const auto& d = steps.back();
    if (t == 0) {  // whole slabs of 5, copied
      for (std::uint64_t z = 0; z < 29; z += 5) {
        const std::uint64_t n = std::min<std::uint64_t>(5, 29 - z);
        ASSERT_EQ(brickfmt_stream_put_slab(st.s, z, n, d.data() + z * plane, n * plane, BRICKFMT_STREAM_COPY),
                  BRICKFMT_OK)
            << brickfmt_stream_last_error();
      }
    } else if (t == 1) {  // odd byte runs that cut through voxels and slices
      std::size_t at = 0, k = 1;
      while (at < d.size()) {
        const std::size_t n = std::min(d.size() - at, k * 977 % 50000 + 1);
        ASSERT_EQ(brickfmt_stream_put_bytes(st.s, d.data() + at, n, BRICKFMT_STREAM_COPY), BRICKFMT_OK);
        at += n;
        ++k;
      }
    } else if (t == 2) {  // borrowed (zero-copy), one slice at a time
      for (std::uint64_t z = 0; z < 29; ++z)
        ASSERT_EQ(brickfmt_stream_put_slab(st.s, z, 1, d.data() + z * plane, plane, BRICKFMT_STREAM_BORROW),
                  BRICKFMT_OK);
    } else {  // the whole step as one block spanning the plane
      const std::uint64_t origin[3] = {0, 0, 0}, extent[3] = {37, 23, 29};
      ASSERT_EQ(brickfmt_stream_put_block(st.s, origin, extent, d.data(), d.size(), BRICKFMT_STREAM_COPY), BRICKFMT_OK);
    }
    EXPECT_EQ(brickfmt_stream_end_step(st.s), BRICKFMT_OK);  // already ended by the last byte: a no-op
  }
  ASSERT_EQ(brickfmt_stream_wait(st.s), BRICKFMT_OK) << brickfmt_stream_last_error();
  brickfmt_stream_stats stats{};
  ASSERT_EQ(brickfmt_stream_get_stats(st.s, &stats), BRICKFMT_OK);
  EXPECT_EQ(stats.steps_written, 4u);
  EXPECT_EQ(stats.bytes_in, 4 * steps[0].size());
  for (int t = 0; t < 4; ++t) {
    char name[32];
    std::snprintf(name, sizeof name, "s_%03d.brick", t);
    EXPECT_EQ(file_bytes(dir.file(name)), converted(desc, steps[t], options, dir.file("ref.brick"))) << "step " << t;
  }
  // brick-convert's provenance, entry for entry.
  auto reader = Reader::open(dir.file("s_002.brick"));
  ASSERT_TRUE(reader.is_ok());
  const Metadata& md = reader->description().volume.metadata;
  ASSERT_NE(find_metadata(md, "converter_settings"), nullptr);
  EXPECT_EQ(*find_metadata(md, "converter_settings"),
            "brick=16,16,8 ghost=2 codec=zstd:3 shuffle=auto layout=morton filter=mean");
  EXPECT_EQ(*find_metadata(md, "source_format"), "raw");
}

TEST(StreamWriter, ManifestListsEveryStepWithItsChecksumAndIsRewrittenEachStep) {
  TempDir dir;
  const brickfmt_volume vol{{9, 8, 7}, BRICKFMT_F64, 1, {0, 0, 0}, {0, 0, 0}};
  Stream st;
  ASSERT_EQ(open_stream(st, dir.file("run/out_%04d.brick"), vol, ""), BRICKFMT_IO_ERROR);  // no run/ yet
  EXPECT_NE(std::string(brickfmt_stream_last_error()).find("run"), std::string::npos);
  std::filesystem::create_directories(dir.file("run"));
  ASSERT_EQ(open_stream(st, dir.file("run/out_%04d.brick"), vol, ""), BRICKFMT_OK);
  auto empty = read_series_manifest(dir.file("run/out.series.json"));  // written at open, no steps yet
  ASSERT_TRUE(empty.is_ok()) << empty.status().message();
  EXPECT_TRUE(empty->steps.empty());
  EXPECT_EQ(empty->volume.dims, (Vec3u{9, 8, 7}));
  EXPECT_EQ(empty->volume.type, VoxelType::kF64);
  EXPECT_EQ(empty->volume.spacing, (Vec3d{1, 1, 1}));  // all zero means 1,1,1
  const auto d = field({9, 8, 7}, 8, 5);
  for (std::int64_t step : {3, 7, 1000}) {
    ASSERT_EQ(brickfmt_stream_begin_step(st.s, step, step * 0.5 + 1e-300), BRICKFMT_OK);
    ASSERT_EQ(brickfmt_stream_put_bytes(st.s, d.data(), d.size(), BRICKFMT_STREAM_COPY), BRICKFMT_OK);
    ASSERT_EQ(brickfmt_stream_wait(st.s), BRICKFMT_OK);
    auto m = read_series_manifest(dir.file("run/out.series.json"));
    ASSERT_TRUE(m.is_ok());
    EXPECT_EQ(m->steps.back().step, step);
  }
  EXPECT_EQ(brickfmt_stream_begin_step(st.s, 1000, 0), BRICKFMT_INVALID_ARGUMENT);  // not increasing
  auto m = read_series_manifest(dir.file("run/out.series.json"));
  ASSERT_TRUE(m.is_ok());
  ASSERT_EQ(m->steps.size(), 3u);
  EXPECT_EQ(m->writer, std::string("brickfmt-stream ") + brickfmt_stream_library_version());
  EXPECT_EQ(m->settings, "brick=64 ghost=1 codec=lz4 shuffle=auto layout=hilbert filter=mean");
  const SeriesStep* s7 = find_series_step(*m, 7);
  ASSERT_NE(s7, nullptr);
  EXPECT_EQ(s7->file, "out_0007.brick");
  EXPECT_EQ(s7->time, 7 * 0.5 + 1e-300);  // round-trips exactly
  EXPECT_EQ(find_series_step(*m, 4), nullptr);
  EXPECT_EQ(series_step_path(*m, *s7), dir.file("run/out_0007.brick"));
  EXPECT_TRUE(verify_series_step(*m, *s7).is_ok());
  EXPECT_TRUE(is_series_manifest(dir.file("run/out.series.json")));
  EXPECT_FALSE(is_series_manifest(dir.file("run/out_0007.brick")));
  {  // a damaged step is found
    std::fstream f(dir.file("run/out_0007.brick"), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x5a');
  }
  const Status bad = verify_series_step(*m, *s7);
  EXPECT_EQ(bad.code(), ErrorCode::kCorrupt);
  EXPECT_NE(bad.message().find("the manifest says"), std::string::npos);
}

TEST(StreamWriter, MisuseGetsOneClearStatusAndTheStreamGoesOn) {
  TempDir dir;
  const brickfmt_volume vol{{10, 10, 10}, BRICKFMT_U8, 1, {1, 1, 1}, {0, 0, 0}};
  Stream st;
  ASSERT_EQ(open_stream(st, dir.file("m_%d.brick"), vol, "brick=4"), BRICKFMT_OK);
  std::vector<std::byte> d(1000, std::byte{7});
  EXPECT_EQ(brickfmt_stream_put_slab(st.s, 1, 1, d.data(), 100, 0), BRICKFMT_INVALID_ARGUMENT);  // not slice 0
  EXPECT_NE(std::string(brickfmt_stream_last_error()).find("z order"), std::string::npos);
  EXPECT_EQ(brickfmt_stream_put_slab(st.s, 0, 2, d.data(), 100, 0), BRICKFMT_INVALID_ARGUMENT);  // size
  EXPECT_EQ(brickfmt_stream_put_slab(st.s, 0, 2, d.data(), 200, 7), BRICKFMT_INVALID_ARGUMENT);  // flags
  const std::uint64_t o[3] = {0, 0, 0}, half[3] = {5, 10, 10};
  EXPECT_EQ(brickfmt_stream_put_block(st.s, o, half, d.data(), 500, 0), BRICKFMT_UNSUPPORTED);
  EXPECT_NE(std::string(brickfmt_stream_last_error()).find("x-y plane"), std::string::npos);
  const std::uint64_t out_of_range[3] = {0, 0, 11};
  EXPECT_EQ(brickfmt_stream_put_block(st.s, o, out_of_range, d.data(), 1100, 0), BRICKFMT_INVALID_ARGUMENT);
  ASSERT_EQ(brickfmt_stream_put_slab(st.s, 0, 3, d.data(), 300, 0), BRICKFMT_OK);
  EXPECT_EQ(brickfmt_stream_begin_step(st.s, 5, 0), BRICKFMT_INVALID_ARGUMENT);             // step 0 is open
  EXPECT_EQ(brickfmt_stream_put_bytes(st.s, d.data(), 701, 0), BRICKFMT_INVALID_ARGUMENT);  // one too many
  // Ended short: no file, and the next step works.
  EXPECT_EQ(brickfmt_stream_end_step(st.s), BRICKFMT_CORRUPT);
  EXPECT_NE(std::string(brickfmt_stream_last_error()).find("300 of its 1000"), std::string::npos);
  ASSERT_EQ(brickfmt_stream_put_bytes(st.s, d.data(), 1000, 0), BRICKFMT_OK);  // step 1
  // Abandoned: no file, not an error.
  ASSERT_EQ(brickfmt_stream_put_bytes(st.s, d.data(), 10, 0), BRICKFMT_OK);  // step 2
  EXPECT_EQ(brickfmt_stream_abandon_step(st.s), BRICKFMT_OK);
  EXPECT_EQ(brickfmt_stream_wait(st.s), BRICKFMT_OK);  // the short step was reported by end_step already
  EXPECT_FALSE(std::filesystem::exists(dir.file("m_0.brick")));
  EXPECT_TRUE(std::filesystem::exists(dir.file("m_1.brick")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("m_2.brick")));
  // Closing with a step open abandons it and says so.
  ASSERT_EQ(brickfmt_stream_put_bytes(st.s, d.data(), 10, 0), BRICKFMT_OK);  // step 3
  EXPECT_EQ(brickfmt_stream_close(st.s), BRICKFMT_CANCELLED);
  st.s = nullptr;
  EXPECT_FALSE(std::filesystem::exists(dir.file("m_3.brick")));
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))  // nothing half-written left over
    EXPECT_TRUE(e.path().extension() == ".brick" || e.path().extension() == ".json") << e.path();
  auto m = read_series_manifest(dir.file("m.series.json"));
  ASSERT_TRUE(m.is_ok());
  ASSERT_EQ(m->steps.size(), 1u);
  EXPECT_EQ(m->steps[0].step, 1);
}

TEST(StreamWriter, OpenChecksEverythingBeforeTheFirstStep) {
  TempDir dir;
  const std::string p = dir.file("o_%d.brick");
  brickfmt_volume vol{{64, 64, 64}, BRICKFMT_F32, 1, {0, 0, 0}, {0, 0, 0}};
  Stream st;
  auto expect = [&](int code, const brickfmt_volume& v, const std::string& options, const std::string& pattern,
                    const std::string& words) {
    EXPECT_EQ(open_stream(st, pattern, v, options), code) << options << " " << pattern;
    EXPECT_NE(std::string(brickfmt_stream_last_error()).find(words), std::string::npos) << brickfmt_stream_last_error();
    EXPECT_EQ(st.s, nullptr);
  };
  expect(BRICKFMT_INVALID_ARGUMENT, vol, "codec=zstd:99", p, "codec");
  expect(BRICKFMT_INVALID_ARGUMENT, vol, "bricks=32", p, "unknown stream option 'bricks'");
  expect(BRICKFMT_INVALID_ARGUMENT, vol, "brick", p, "not key=value");
  expect(BRICKFMT_INVALID_ARGUMENT, vol, "memory=lots", p, "memory");
  expect(BRICKFMT_INVALID_ARGUMENT, vol, "ghost=9", p, "ghost");
  ASSERT_EQ(open_stream(st, dir.file("%d"), vol, "quantize=8"), BRICKFMT_OK);  // fine for f32 ...
  brickfmt_stream_close(st.s);
  st.s = nullptr;
  brickfmt_volume ints = vol;
  ints.type = BRICKFMT_I32;
  expect(BRICKFMT_INVALID_ARGUMENT, ints, "quantize=8", p, "float");  // ... lossy on integers is not
  expect(BRICKFMT_OUT_OF_MEMORY, vol, "memory=1MiB", p, "memory budget");
  expect(BRICKFMT_INVALID_ARGUMENT, vol, "", dir.file("o_%s.brick"), "integer conversion");
  expect(BRICKFMT_INVALID_ARGUMENT, vol, "", dir.file("o_%d_%d.brick"), "more than one");
  expect(BRICKFMT_IO_ERROR, vol, "", "/nonexistent-dir/o_%d.brick", "not writable");
  expect(BRICKFMT_IO_ERROR, vol, "manifest=/nonexistent-dir/m.json", p, "manifest");
  brickfmt_volume bad = vol;
  bad.type = 10;
  expect(BRICKFMT_INVALID_ARGUMENT, bad, "", p, "voxel type");
  bad = vol;
  bad.components = 5;
  expect(BRICKFMT_INVALID_ARGUMENT, bad, "", p, "components");
  bad = vol;
  bad.dims[1] = 0;
  expect(BRICKFMT_INVALID_ARGUMENT, bad, "", p, "");
  bad = vol;
  bad.spacing[0] = -1;
  expect(BRICKFMT_INVALID_ARGUMENT, bad, "", p, "");
  EXPECT_EQ(brickfmt_stream_open(nullptr, &vol, nullptr, &st.s), BRICKFMT_INVALID_ARGUMENT);
}

TEST(StreamWriter, ABuildThatFailsLeavesNoFileAndIsReportedOnce) {
  TempDir dir;
  std::filesystem::create_directories(dir.file("gone"));
  const brickfmt_volume vol{{16, 16, 16}, BRICKFMT_U8, 1, {0, 0, 0}, {0, 0, 0}};
  Stream st;
  ASSERT_EQ(open_stream(st, dir.file("gone/f_%d.brick"), vol, "manifest=" + dir.file("f.series.json")), BRICKFMT_OK);
  std::filesystem::remove_all(dir.file("gone"));  // the target directory disappears under the stream
  std::vector<std::byte> d(16 * 16 * 16, std::byte{1});
  int rc = BRICKFMT_OK;
  for (std::uint64_t z = 0; z < 16 && rc == BRICKFMT_OK; ++z)
    rc = brickfmt_stream_put_slab(st.s, z, 1, d.data() + z * 256, 256, 0);
  const int end = brickfmt_stream_end_step(st.s);
  const int waited = brickfmt_stream_wait(st.s);
  // Every call about the failed step says so once the worker knows; wait reports only what
  // no call has (the worker may meet the error before or after the last put).
  EXPECT_TRUE(rc == BRICKFMT_IO_ERROR || end == BRICKFMT_IO_ERROR || waited == BRICKFMT_IO_ERROR)
      << rc << " " << end << " " << waited;
  if (rc == BRICKFMT_IO_ERROR || end == BRICKFMT_IO_ERROR) {
    EXPECT_EQ(waited, BRICKFMT_OK);
  }
  if (rc == BRICKFMT_IO_ERROR) {
    EXPECT_EQ(end, BRICKFMT_IO_ERROR);
  }
  std::filesystem::create_directories(dir.file("gone"));
  ASSERT_EQ(brickfmt_stream_put_bytes(st.s, d.data(), d.size(), 0), BRICKFMT_OK);  // the next step is fine
  EXPECT_EQ(brickfmt_stream_close(st.s), BRICKFMT_OK);
  st.s = nullptr;
  EXPECT_FALSE(std::filesystem::exists(dir.file("gone/f_0.brick")));
  EXPECT_TRUE(std::filesystem::exists(dir.file("gone/f_1.brick")));
}

TEST(StreamWriter, QueueIsBoundedAndMetadataIsAdded) {
  TempDir dir;
  const brickfmt_volume vol{{256, 256, 40}, BRICKFMT_U16, 1, {0, 0, 0}, {0, 0, 0}};
  Stream st;
  ASSERT_EQ(open_stream(st, dir.file("q.brick"), vol, "queue=2MiB;manifest=none;threads=1"), BRICKFMT_OK);
  ASSERT_EQ(brickfmt_stream_set_metadata(st.s, "units", "kelvin"), BRICKFMT_OK);
  EXPECT_EQ(brickfmt_stream_set_metadata(st.s, "", "x"), BRICKFMT_INVALID_ARGUMENT);
  const auto d = field({256, 256, 40}, 2, 9);  // 5 MiB in one put, through a 2 MiB queue
  ASSERT_EQ(brickfmt_stream_put_bytes(st.s, d.data(), d.size(), 0), BRICKFMT_OK);
  ASSERT_EQ(brickfmt_stream_wait(st.s), BRICKFMT_OK);
  brickfmt_stream_stats s{};
  ASSERT_EQ(brickfmt_stream_get_stats(st.s, &s), BRICKFMT_OK);
  EXPECT_LE(s.queue_peak_bytes, 2u << 20);
  EXPECT_EQ(s.queue_bytes, 0u);
  EXPECT_EQ(brickfmt_stream_begin_step(st.s, 1, 0), BRICKFMT_INVALID_ARGUMENT);  // no %d: one step only
  EXPECT_FALSE(std::filesystem::exists(dir.file("q.series.json")));
  auto r = Reader::open(dir.file("q.brick"));
  ASSERT_TRUE(r.is_ok());
  ASSERT_NE(find_metadata(r->description().volume.metadata, "units"), nullptr);
  EXPECT_EQ(*find_metadata(r->description().volume.metadata, "units"), "kelvin");
}

TEST(StreamWriter, FileRangesAreReadBackByTheWorkerAndAShortFileFailsTheStep) {
  TempDir dir;
  const brickfmt_volume vol{{50, 40, 30}, BRICKFMT_I16, 1, {0, 0, 0}, {0, 0, 0}};
  const VolumeDesc desc{{50, 40, 30}, VoxelType::kI16, 1, {1, 1, 1}, {0, 0, 0}, {}};
  const auto d = field(desc.dims, 2, 11);
  {
    std::ofstream raw(dir.file("dump.raw"), std::ios::binary);
    raw.write("HEADER", 6);
    raw.write(reinterpret_cast<const char*>(d.data()), static_cast<std::streamsize>(d.size()));
  }
  const int fd = ::open(dir.file("dump.raw").c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  Stream st;
  ASSERT_EQ(open_stream(st, dir.file("r_%d.brick"), vol, "queue=2MiB"), BRICKFMT_OK);
  for (std::uint64_t at = 0; at < d.size(); at += 7777) {
    const std::uint64_t n = std::min<std::uint64_t>(7777, d.size() - at);
    ASSERT_EQ(brickfmt_stream_put_file(st.s, fd, 6 + at, n), BRICKFMT_OK) << brickfmt_stream_last_error();
  }
  ::close(fd);  // the stream reads through its own duplicate
  ASSERT_EQ(brickfmt_stream_wait(st.s), BRICKFMT_OK) << brickfmt_stream_last_error();
  EXPECT_EQ(file_bytes(dir.file("r_0.brick")), converted(desc, d, "", dir.file("ref.brick")));
  // Bytes past the file's end: the step fails as the worker meets them, no file.
  const int short_fd = ::open(dir.file("dump.raw").c_str(), O_RDONLY);
  const int put = brickfmt_stream_put_file(st.s, short_fd, 1000, d.size());  // the worker may be that quick
  const std::string put_error = brickfmt_stream_last_error();
  ::close(short_fd);
  const int waited = brickfmt_stream_wait(st.s);
  EXPECT_EQ(put == BRICKFMT_IO_ERROR ? waited : put, BRICKFMT_OK);
  EXPECT_EQ(put == BRICKFMT_IO_ERROR ? put : waited, BRICKFMT_IO_ERROR);
  const std::string error = put == BRICKFMT_IO_ERROR ? put_error : brickfmt_stream_last_error();
  EXPECT_NE(error.find("shorter"), std::string::npos) << error;
  EXPECT_FALSE(std::filesystem::exists(dir.file("r_1.brick")));
  EXPECT_EQ(brickfmt_stream_put_file(st.s, -1, 0, 10), BRICKFMT_INVALID_ARGUMENT);
}

TEST(JsonText, ParsesStrictlyAndAgreesWithASecondReader) {
  using detail::JsonValue;
  auto v = detail::parse_json(R"( {"a": [1, -2, 3.5e2, true, false, null], "s": "x\"\u00e9\ud83d\ude00\n", "n": -0} )");
  ASSERT_TRUE(v.is_ok()) << v.status().message();
  const JsonValue* a = v->find("a");
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->items[0].as_uint64(), 1u);
  EXPECT_EQ(a->items[1].as_int64(), -2);
  EXPECT_FALSE(a->items[1].as_uint64());
  EXPECT_FALSE(a->items[2].as_int64());  // 3.5e2 is written as a real
  EXPECT_EQ(a->items[2].as_double(), 350.0);
  EXPECT_TRUE(a->items[3].boolean);
  EXPECT_FALSE(a->items[4].boolean);
  EXPECT_EQ(a->items[5].kind, JsonValue::Kind::kNull);
  EXPECT_EQ(*v->find("s")->as_string(), "x\"\xc3\xa9\xf0\x9f\x98\x80\n");
  for (const char* bad :
       {"", "{", "[1,]", "{\"a\":1,}", "{\"a\" 1}", "01", "1.", "-", ".5", "1e", "\"\x01\"", "\"\\x\"", "\"\\ud800\"",
        "[1] 2", "{\"a\":1,\"a\":2}", "nul", "tru", "// c\n1", "18446744073709551616"}) {
    auto r = detail::parse_json(bad);
    if (std::string(bad) == "18446744073709551616") {  // valid JSON, but no uint64
      ASSERT_TRUE(r.is_ok());
      EXPECT_FALSE(r->as_uint64());
      EXPECT_EQ(r->as_double(), 18446744073709551616.0);
      continue;
    }
    EXPECT_FALSE(r.is_ok()) << bad;
  }
  EXPECT_FALSE(detail::parse_json(std::string(100, '[') + std::string(100, ']')).is_ok());  // too deep
  EXPECT_FALSE(detail::parse_json("1e999")->as_double());                                   // not finite
  // What the writers produce reads back exactly, through nlohmann's reader too.
  std::mt19937_64 rng(1);
  for (int i = 0; i < 200; ++i) {
    double d;
    const std::uint64_t bits = rng();
    std::memcpy(&d, &bits, sizeof d);
    if (!std::isfinite(d)) continue;
    const std::string text = detail::json_number(d);
    EXPECT_EQ(detail::parse_json(text)->as_double(), d) << text;
    EXPECT_EQ(nlohmann::json::parse(text).get<double>(), d) << text;
  }
  std::string all;
  for (int c = 1; c < 256; ++c) all += static_cast<char>(c);
  EXPECT_EQ(*detail::parse_json(detail::json_string(all))->as_string(), all);
}

TEST(SeriesManifest, DamagedManifestsGiveAStatusNeverACrash) {
  SeriesManifest m;
  m.volume.dims = {7, 8, 9};
  for (int i = 0; i < 5; ++i) m.steps.push_back({i * 3, i * 0.5, "s" + std::to_string(i) + ".brick", 100u + i, 7u * i});
  const std::string good = encode_series_manifest(m);
  std::mt19937 rng(17);
  int accepted = 0;
  for (int trial = 0; trial < 3000; ++trial) {  // flip, drop, insert and truncate bytes (run under ASan in CI)
    std::string t = good;
    for (int k = 1 + static_cast<int>(rng() % 4); k > 0 && !t.empty(); --k) {
      const std::size_t at = rng() % t.size();
      switch (rng() % 4) {
        case 0:
          t[at] = static_cast<char>(rng());
          break;
        case 1:
          t.erase(at, 1 + rng() % 8);
          break;
        case 2:
          t.insert(at, 1, "{}[],:\"\\0-e."[rng() % 13]);
          break;
        default:
          t.resize(at);
      }
    }
    auto r = parse_series_manifest(t, "m.json");
    if (r.is_ok()) {
      ++accepted;  // still a valid manifest: then its steps are in order
      for (std::size_t i = 1; i < r->steps.size(); ++i) EXPECT_LT(r->steps[i - 1].step, r->steps[i].step);
    } else {
      EXPECT_TRUE(r.status().code() == ErrorCode::kCorrupt || r.status().code() == ErrorCode::kUnsupported)
          << r.status().message();
    }
  }
  EXPECT_LT(accepted, 3000);
}

TEST(StepPattern, FormatsOneIntegerAndNamesTheManifest) {
  auto p = detail::StepPattern::parse("dir/out_%04d.brick");
  ASSERT_TRUE(p.is_ok());
  EXPECT_EQ(p->format(12), "dir/out_0012.brick");
  EXPECT_EQ(p->format(-3), "dir/out_-003.brick");
  EXPECT_EQ(p->format(123456), "dir/out_123456.brick");
  EXPECT_EQ(p->format(INT64_MIN), "dir/out_-9223372036854775808.brick");
  EXPECT_EQ(p->default_manifest(), "dir/out.series.json");
  EXPECT_EQ(detail::StepPattern::parse("a%%b%5ic.brick")->format(7), "a%b    7c.brick");
  EXPECT_EQ(detail::StepPattern::parse("run/%u.brick")->default_manifest(), "run/series.json");
  EXPECT_EQ(detail::StepPattern::parse("one.brick")->default_manifest(), "one.series.json");
  EXPECT_FALSE(detail::StepPattern::parse("x%.brick").is_ok());
  EXPECT_FALSE(detail::StepPattern::parse("x%ld.brick").is_ok());
  EXPECT_FALSE(detail::StepPattern::parse("x%n").is_ok());
  EXPECT_FALSE(detail::StepPattern::parse("x%099d").is_ok());
  EXPECT_FALSE(detail::StepPattern::parse("").is_ok());
}

TEST(SeriesManifest, ReaderChecksEveryField) {
  SeriesManifest m;
  m.volume.dims = {4, 5, 6};
  m.volume.type = VoxelType::kI16;
  m.steps = {{1, 0.5, "a.brick", 10, 0xfedcba9876543210ull}, {2, 1.0, "sub/b.brick", 11, 1}};
  const std::string good = encode_series_manifest(m);
  auto back = parse_series_manifest(good, "/x/m.json");
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  EXPECT_EQ(back->steps[0].file_xxh3, 0xfedcba9876543210ull);
  EXPECT_EQ(series_step_path(*back, back->steps[1]), "/x/sub/b.brick");
  auto broken = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const std::size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    return parse_series_manifest(t, "m.json").status();
  };
  EXPECT_EQ(broken("\"version\": [1, 0]", "\"version\": [2, 0]").code(), ErrorCode::kUnsupported);
  EXPECT_EQ(broken("\"version\": [1, 0]", "\"version\": [1, 7]").code(), ErrorCode::kOk);  // a newer minor: read
  EXPECT_EQ(broken("\"steps\": [", "\"extra\": {\"a\": [1, {}]}, \"steps\": [").code(),
            ErrorCode::kOk);  // unknown: ignored
  EXPECT_EQ(broken("\"steps\": [", "\"writer\": \"again\", \"steps\": [").code(),
            ErrorCode::kCorrupt);  // duplicate key
  EXPECT_EQ(broken("brickfmt-series", "other").code(), ErrorCode::kCorrupt);
  EXPECT_EQ(broken("\"step\": 2", "\"step\": 1").code(), ErrorCode::kCorrupt);  // not increasing
  EXPECT_EQ(broken("\"step\": 2", "\"step\": \"2\"").code(), ErrorCode::kCorrupt);
  EXPECT_EQ(broken("fedcba9876543210", "FEDCBA9876543210").code(), ErrorCode::kCorrupt);
  EXPECT_EQ(broken("\"int16\"", "\"int17\"").code(), ErrorCode::kCorrupt);
  EXPECT_EQ(broken("\"time\": 0.5", "\"time\": null").code(), ErrorCode::kCorrupt);
  EXPECT_EQ(broken("\"bytes\": 10", "\"bytes\": -10").code(), ErrorCode::kCorrupt);
  EXPECT_EQ(parse_series_manifest("{\"format\": \"brickfmt-series\",", "m.json").status().code(), ErrorCode::kCorrupt);
  EXPECT_EQ(parse_series_manifest("[]", "m.json").status().code(), ErrorCode::kCorrupt);
  EXPECT_EQ(read_series_manifest("/nonexistent/m.json").status().code(), ErrorCode::kIo);
}

}  // namespace
}  // namespace brickfmt
