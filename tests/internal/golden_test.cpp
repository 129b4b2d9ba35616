// Golden files (tests/golden, README.md there): files of every format version the
// project has shipped, which every future reader must read exactly, and one
// invalid file per class of damage, each with the error it must give.
//  * valid/manifest.tsv: each file's version and level-0 reference (a raw file made
//    by inputs/make_inputs.py, never by a reader); every level's decoded voxels must
//    also agree with the histograms and brick min/max the writer stored.
//  * valid/spec15_tiny.brick: byte for byte the file printed in spec/FORMAT.md §15.
//  * invalid/manifest.tsv: file, the valid file it was made from, the recipe (below,
//    by name), where it fails (open or read), the error code and a message fragment.
//    The test remakes each file from its recipe and compares: the committed bytes are
//    exactly what the README says. BRICKFMT_WRITE_GOLDEN=1 writes them instead.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <sstream>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "codec/checksum.hpp"
#include "format/scalar_traits.hpp"
#include "memory_source.hpp"

namespace brickfmt {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::byte>;

const fs::path kGolden = BRICKFMT_GOLDEN_DIR;

Bytes read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::string s((std::istreambuf_iterator<char>(f)), {});
  Bytes b(s.size());
  if (!s.empty()) std::memcpy(b.data(), s.data(), s.size());
  return b;
}

std::vector<std::vector<std::string>> read_manifest(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(f, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, '\t');) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

Vec3u parse_dims(const std::string& s) {
  Vec3u d{};
  std::sscanf(s.c_str(), "%lu,%lu,%lu", &d[0], &d[1], &d[2]);
  return d;
}

// ---- valid files --------------------------------------------------------------------

// Spec §9.3, from the text: the key of a scalar's bits, and its bin (the top 16 bits).
template <class T>
std::uint32_t spec_bin(T x) {
  using U = typename detail::UnsignedOfSize<T>::type;
  constexpr unsigned w = 8 * sizeof(T);
  constexpr U sign = U(U(1) << (w - 1));
  U v;
  std::memcpy(&v, &x, sizeof(T));
  U key = v;
  if constexpr (std::is_floating_point_v<T>) {
    key = (v & sign) ? U(~v) : U(v | sign);
  } else if constexpr (std::is_signed_v<T>) {
    key = U(v ^ sign);
  }
  return w <= 16 ? static_cast<std::uint32_t>(key) : static_cast<std::uint32_t>(key >> (w - 16));
}

// Every level's decoded voxels against what the writer stored about them: each brick's
// values within its min/max, and the level histogram (spec §9.3, §9.4) recounted.
void check_level_statistics(const Reader& r, std::size_t k, const std::string& name) {
  const VolumeDesc& v = r.description().volume;
  const Vec3u dims = r.level(k).dims;
  Bytes level(product(dims) * v.voxel_bytes());
  ASSERT_TRUE(r.read_box(k, Box{{0, 0, 0}, dims}, level).is_ok()) << name;
  detail::dispatch_voxel_type(v.type, [&](auto t) {
    using T = decltype(t);
    const T* p = reinterpret_cast<const T*>(level.data());
    for (std::uint32_t c = 0; c < v.components; ++c) {
      std::map<std::uint32_t, std::uint64_t> bins;
      std::uint64_t nans = 0;
      for (std::uint64_t i = 0; i < product(dims); ++i) {
        const T x = p[i * v.components + c];
        if (detail::is_nan(x)) {
          ++nans;
          continue;
        }
        ++bins[spec_bin(x)];
      }
      const LevelHistogram& h = r.histogram(k, c);
      EXPECT_EQ(h.nan_count, nans) << name << " level " << k;
      std::map<std::uint32_t, std::uint64_t> stored;
      for (std::size_t b = 0; b < h.counts.size(); ++b)
        if (h.counts[b]) stored[h.first_bin + static_cast<std::uint32_t>(b)] = h.counts[b];
      EXPECT_EQ(stored, bins) << name << " level " << k << " component " << c << ": histogram";
    }
  });
  const Vec3u g = r.level(k).brick_grid;
  for (std::uint64_t i = 0; i < product(g); ++i) {
    const Vec3u pos{i % g[0], i / g[0] % g[1], i / g[0] / g[1]};
    Bytes b(r.brick_bytes(k, pos, true));
    ASSERT_TRUE(r.read_brick(k, pos, b, true).is_ok()) << name;
    const BrickRecord& rec = r.brick(k, pos);
    detail::dispatch_voxel_type(v.type, [&](auto t) {
      using T = decltype(t);
      const T* p = reinterpret_cast<const T*>(b.data());
      for (std::size_t j = 0; j < b.size() / sizeof(T); ++j) {
        const T x = p[j], lo = rec.min[j % v.components].as<T>(), hi = rec.max[j % v.components].as<T>();
        if (detail::is_nan(x)) continue;
        ASSERT_TRUE(!(x < lo) && !(x > hi)) << name << " level " << k << ": a voxel outside its brick's min/max";
      }
    });
  }
}

template <class T>
void expect_close(const Bytes& got, const Bytes& want, double tolerance, const std::string& name) {
  ASSERT_EQ(got.size(), want.size()) << name;
  const T* g = reinterpret_cast<const T*>(got.data());
  const T* w = reinterpret_cast<const T*>(want.data());
  for (std::size_t i = 0; i < got.size() / sizeof(T); ++i) {
    if (std::isnan(w[i])) {  // non-finite voxels are stored exactly (spec §8.7)
      ASSERT_EQ(std::memcmp(&g[i], &w[i], sizeof(T)), 0) << name << " voxel " << i;
    } else {
      ASSERT_LE(std::fabs(static_cast<double>(g[i]) - static_cast<double>(w[i])), tolerance) << name << " voxel " << i;
    }
  }
}

TEST(GoldenValid, EveryShippedVersionReadsExactly) {
  const auto rows = read_manifest(kGolden / "valid" / "manifest.tsv");
  ASSERT_GE(rows.size(), 15u);
  std::map<int, int> per_minor;
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), 7u) << row[0];
    const std::string& name = row[0];
    const int minor = std::stoi(row[1]);
    ++per_minor[minor];
    auto r = Reader::open((kGolden / "valid" / name).string());
    ASSERT_TRUE(r.is_ok()) << name << ": " << r.status().message();
    const VolumeDesc& v = r->description().volume;
    EXPECT_EQ(r->description().version_minor, minor) << name;
    EXPECT_EQ(voxel_type_name(v.type), row[3]) << name;
    EXPECT_EQ(v.components, std::stoul(row[4])) << name;
    EXPECT_EQ(v.dims, parse_dims(row[5])) << name;
    const double tolerance = std::stod(row[6]);
    const Bytes want = read_bytes(kGolden / "inputs" / row[2]);
    Bytes level0(product(v.dims) * v.voxel_bytes());
    ASSERT_TRUE(r->read_box(0, Box{{0, 0, 0}, v.dims}, level0).is_ok()) << name;
    if (tolerance == 0) {
      EXPECT_TRUE(level0 == want) << name << ": level 0 differs from " << row[2];
    } else {
      ASSERT_TRUE(r->description().lossy.has_value()) << name;
      EXPECT_LE(r->description().lossy->max_abs_error, tolerance) << name;
      if (v.type == VoxelType::kF32) expect_close<float>(level0, want, tolerance, name);
      if (v.type == VoxelType::kF64) expect_close<double>(level0, want, tolerance, name);
    }
    for (std::size_t k = 0; k < r->level_count(); ++k) check_level_statistics(*r, k, name);
  }
  EXPECT_GE(per_minor[0], 5);
  EXPECT_GE(per_minor[1], 5);
  EXPECT_GE(per_minor[2], 4);
}

// The §15 volume, written by the library as the spec describes it.
Bytes build_spec_tiny_file(const std::string& path) {
  VolumeDesc d;
  d.dims = {3, 2, 1};
  d.type = VoxelType::kU8;
  testing::MemorySource src(d, read_bytes(kGolden / "inputs" / "tiny_u8_3x2x1.raw"));
  BuildOptions o;
  o.brick_inner = {2, 2, 1};
  o.ghost = 0;
  o.chain.codec = CodecSpec{CodecId::kNone, 0};
  o.layout = Layout::kScanline;
  o.threads = 1;
  EXPECT_TRUE(build_file(src, o, path).is_ok());
  return read_bytes(path);
}

TEST(GoldenValid, SpecTinyFileIsByteForByteWhatTheSpecPrints) {
  testing::TempDir tmp;
  const Bytes built = build_spec_tiny_file(tmp.file("tiny.brick"));
  if (std::getenv("BRICKFMT_WRITE_GOLDEN") != nullptr) {
    std::ofstream(kGolden / "valid" / "spec15_tiny.brick", std::ios::binary)
        .write(reinterpret_cast<const char*>(built.data()), static_cast<std::streamsize>(built.size()));
  }
  const Bytes golden = read_bytes(kGolden / "valid" / "spec15_tiny.brick");
  ASSERT_EQ(golden.size(), 4104u);
  // Every hex line of §15's dump ("000001c0: 0210 0000 ...") names bytes at an offset.
  std::ifstream spec(fs::path(BRICKFMT_SOURCE_DIR) / "spec" / "FORMAT.md");
  std::string text((std::istreambuf_iterator<char>(spec)), {});
  const std::size_t from = text.find("## 15. Appendix");
  ASSERT_NE(from, std::string::npos);
  std::stringstream lines(text.substr(from));
  const std::regex hex_line(R"(^([0-9a-f]{8}): ((?:[0-9a-f]{4} ?){1,8}))");
  int checked = 0;
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (!std::regex_search(line, m, hex_line)) continue;
    std::size_t at = std::stoul(m[1].str(), nullptr, 16);
    std::string digits = m[2].str();
    digits.erase(std::remove(digits.begin(), digits.end(), ' '), digits.end());
    for (std::size_t i = 0; i + 1 < digits.size(); i += 2, ++at) {
      ASSERT_LT(at, golden.size());
      EXPECT_EQ(std::to_integer<unsigned>(golden[at]), std::stoul(digits.substr(i, 2), nullptr, 16))
          << "byte 0x" << std::hex << at << " differs from spec §15";
      ++checked;
    }
  }
  EXPECT_GT(checked, 400);
  for (std::size_t at = 0x2b8; at < 0x1000; ++at) ASSERT_EQ(golden[at], std::byte{0}) << "padding byte " << at;
  // And the library still writes exactly this file.
  EXPECT_TRUE(built == golden);
}

// ---- invalid files ------------------------------------------------------------------

void put_u64(Bytes& b, std::size_t at, std::uint64_t v) { std::memcpy(b.data() + at, &v, 8); }
void put_u32(Bytes& b, std::size_t at, std::uint32_t v) { std::memcpy(b.data() + at, &v, 4); }
void put_u16(Bytes& b, std::size_t at, std::uint16_t v) { std::memcpy(b.data() + at, &v, 2); }
std::uint64_t get_u64(const Bytes& b, std::size_t at) {
  std::uint64_t v;
  std::memcpy(&v, b.data() + at, 8);
  return v;
}
std::uint32_t get_u32(const Bytes& b, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

void fix_super(Bytes& b) { put_u64(b, 56, detail::checksum64(std::span(b).first(56))); }
void fix_index(Bytes& b) {
  put_u64(b, 32, detail::checksum64(std::span(b).subspan(64, get_u64(b, 24))));
  fix_super(b);
}

// Where things are in a valid base file (found by reading it).
struct Layout {
  std::size_t records = 0;       // file offset of record 0
  std::size_t record_bytes = 0;  // 32 + 16·C
  std::vector<BrickRecord> all;  // level 0 first
  std::size_t histograms = 0;    // file offset of the first histogram block
  std::size_t sections = 0;      // file offset of the section count (≥ 1.1)
};
Layout layout_of(const Bytes& b) {
  auto r = Reader::open(make_memory_file(b));
  EXPECT_TRUE(r.is_ok()) << r.status().message();
  Layout l;
  l.record_bytes = 32 + 16 * r->description().volume.components;
  l.records = 64 + 128 + 128 * r->level_count();
  for (std::size_t k = 0; k < r->level_count(); ++k)
    for (const BrickRecord& rec : r->bricks(k)) l.all.push_back(rec);
  l.histograms = l.records + l.all.size() * l.record_bytes;
  std::size_t at = l.histograms;
  for (std::size_t k = 0; k < r->level_count(); ++k)
    for (std::uint32_t c = 0; c < r->description().volume.components; ++c)
      at += 16 + 8 * std::size_t{get_u32(b, at + 4)};
  std::uint32_t entries = get_u32(b, at);
  at += 4;
  for (std::uint32_t i = 0; i < entries; ++i) {
    at += 4 + get_u32(b, at);
    at += 4 + get_u32(b, at);
  }
  l.sections = at;
  return l;
}
std::size_t record_at(const Layout& l, std::size_t i) { return l.records + i * l.record_bytes; }
// The first record (in record order) with `pred`, and the one last on disk.
std::size_t first_record(const Layout& l, const std::function<bool(const BrickRecord&)>& pred) {
  for (std::size_t i = 0; i < l.all.size(); ++i)
    if (pred(l.all[i])) return i;
  ADD_FAILURE() << "no such record";
  return 0;
}
std::size_t last_on_disk(const Layout& l) {
  std::size_t best = 0;
  for (std::size_t i = 0; i < l.all.size(); ++i)
    if (l.all[i].offset > l.all[best].offset) best = i;
  return best;
}
// Sets record i's checksum to its stored bytes', then the index and superblock checksums.
void fix_brick(Bytes& b, const Layout& l, std::size_t i) {
  const std::size_t at = record_at(l, i);
  const std::uint64_t off = get_u64(b, at), n = get_u64(b, at + 8);
  put_u64(b, at + 16, detail::checksum64(std::span(b).subspan(off, n)));
  fix_index(b);
}
// Grows the file by `extra` (the last brick's stored bytes run into them).
void grow_last_brick(Bytes& b, const Layout& l, const Bytes& extra) {
  const std::size_t i = last_on_disk(l);
  b.insert(b.end(), extra.begin(), extra.end());
  put_u64(b, record_at(l, i) + 8, l.all[i].stored_bytes + extra.size());
  put_u64(b, 48, b.size());
  fix_brick(b, l, i);
}

using Recipe = std::function<void(Bytes&)>;
// Index header byte `at` (index offset) or byte `at` of brick record 0 set to `v`, index checksum fixed.
Recipe header_byte(std::size_t at, std::uint8_t v) {
  return [=](Bytes& b) {
    b[64 + at] = std::byte{v};
    fix_index(b);
  };
}
Recipe record0_byte(std::size_t at, std::uint8_t v) {
  return [=](Bytes& b) {
    b[layout_of(b).records + at] = std::byte{v};
    fix_index(b);
  };
}
const std::map<std::string, Recipe>& recipes() {
  auto is = [](CodecId c) { return [c](const BrickRecord& r) { return !r.is_constant() && r.codec == c; }; };
  static const std::map<std::string, Recipe> all = {
      // Superblock (S1..S7)
      {"bad-magic", [](Bytes& b) { b[0] = std::byte{'X'}; }},
      {"major-version-2",
       [](Bytes& b) {
         put_u16(b, 8, 2);
         fix_super(b);
       }},
      {"superblock-checksum", [](Bytes& b) { b[56] ^= std::byte{1}; }},
      {"superblock-flags",
       [](Bytes& b) {
         put_u32(b, 12, 1);
         fix_super(b);
       }},
      {"truncated-file", [](Bytes& b) { b.pop_back(); }},
      {"appended-byte", [](Bytes& b) { b.push_back(std::byte{0}); }},
      {"payload-offset-inside-index",
       [](Bytes& b) {
         put_u64(b, 40, 128);
         fix_super(b);
       }},
      // Index header and level table (I1, H1..H7, L1..L4)
      {"index-checksum", [](Bytes& b) { b[64 + 20] ^= std::byte{1}; }},
      {"index-magic",
       [](Bytes& b) {
         b[64] = std::byte{'X'};
         fix_index(b);
       }},
      {"unknown-voxel-type", header_byte(92, 10)},
      {"unknown-codec", header_byte(97, 9)},
      {"unknown-codec-newer-minor",
       [](Bytes& b) {
         b[64 + 97] = std::byte{9};
         put_u16(b, 10, 3);
         fix_index(b);
       }},
      {"reserved-header-byte", header_byte(99, 1)},
      {"record-bytes",
       [](Bytes& b) {
         put_u32(b, 64 + 100, 56);
         fix_index(b);
       }},
      {"level-count-0",
       [](Bytes& b) {
         put_u32(b, 64 + 4, 0);
         fix_index(b);
       }},
      {"level-dims",
       [](Bytes& b) {
         put_u64(b, 64 + 128 + 128, 3);  // level 1 dims.x: ceil(3 / 2) is 2
         fix_index(b);
       }},
      // Brick records (R2..R6)
      {"offset-out-of-range",
       [](Bytes& b) {
         put_u64(b, layout_of(b).records, 5000);
         fix_index(b);
       }},
      {"overlapping-bricks",
       [](Bytes& b) {
         const Layout l = layout_of(b);  // record 0 holds [4098, 4102): record 1 moves into it
         put_u64(b, record_at(l, 1), 4100);
         fix_index(b);
       }},
      {"wrong-stored-length",
       [](Bytes& b) {
         put_u64(b, layout_of(b).records + 8, 3);
         fix_index(b);
       }},
      {"codec-level-of-none", record0_byte(25, 1)},
      {"unknown-filter-bit", record0_byte(26, 8)},
      {"constant-with-payload", record0_byte(27, 1)},
      {"slot-padding", record0_byte(33, 1)},
      // Histograms, metadata, sections (G1, M1, E1, X1)
      {"histogram-bin-range",
       [](Bytes& b) {
         put_u32(b, layout_of(b).histograms, 300);
         fix_index(b);
       }},
      {"metadata-count",
       [](Bytes& b) {
         const Layout l = layout_of(b);
         put_u32(b, l.sections - 4, 1000);
         fix_index(b);
       }},
      {"sections-in-a-1.0-file",
       [](Bytes& b) {
         put_u16(b, 10, 0);  // 1.0 has no section area: its 4-byte count is left over
         fix_index(b);
       }},
      {"section-count",
       [](Bytes& b) {
         put_u32(b, layout_of(b).sections, 5);
         fix_index(b);
       }},
      // Payloads, found when a brick is read (B1..B4)
      {"brick-checksum", [](Bytes& b) { b[4098] ^= std::byte{0xff}; }},
      {"lz4-truncated-block",
       [is](Bytes& b) {
         const Layout l = layout_of(b);
         const std::size_t i = first_record(l, is(CodecId::kLz4));
         put_u64(b, record_at(l, i) + 8, l.all[i].stored_bytes - 1);
         fix_brick(b, l, i);
       }},
      {"zstd-two-frames",
       [](Bytes& b) {
         const Layout l = layout_of(b);
         const BrickRecord& last = l.all[last_on_disk(l)];
         const Bytes frame(b.begin() + static_cast<std::ptrdiff_t>(last.offset), b.end());
         grow_last_brick(b, l, frame);
       }},
      {"zstd-not-a-frame",
       [is](Bytes& b) {
         const Layout l = layout_of(b);
         const std::size_t i = first_record(l, is(CodecId::kZstd));
         b[l.all[i].offset] ^= std::byte{0xff};  // the frame's magic number
         fix_brick(b, l, i);
       }},
      {"bzip2-trailing-bytes", [](Bytes& b) { grow_last_brick(b, layout_of(b), Bytes(3, std::byte{0})); }},
      {"zfp-stream-lengths",
       [is](Bytes& b) {
         const Layout l = layout_of(b);
         const std::size_t i = first_record(l, is(CodecId::kZfp));
         put_u32(b, l.all[i].offset, get_u32(b, l.all[i].offset) + 8);
         fix_brick(b, l, i);
       }},
      {"quantized-negative-scale",
       [](Bytes& b) {
         const Layout l = layout_of(b);
         const std::size_t i = first_record(l, [](const BrickRecord& r) { return r.filters == kFilterQuantize8; });
         const double scale = -1;
         std::memcpy(b.data() + l.all[i].offset + 8, &scale, 8);  // component 0: offset, then scale
         fix_brick(b, l, i);
       }},
      // Lossy sections (R5, X3)
      {"lossy-section-missing",
       [](Bytes& b) {
         put_u32(b, layout_of(b).sections + 4, 99);  // tag 2 becomes an unknown tag
         fix_index(b);
       }},
      {"lossy-in-a-1.1-file",
       [](Bytes& b) {
         put_u16(b, 10, 1);
         fix_index(b);
       }},
      {"zfp-error-above-tolerance",
       [](Bytes& b) {
         const std::size_t at = layout_of(b).sections + 4 + 16;  // the first section's payload
         double nominal;
         std::memcpy(&nominal, b.data() + at + 8, 8);
         const double twice = 2 * nominal;
         std::memcpy(b.data() + at + 16, &twice, 8);
         std::memcpy(b.data() + at + 32, &twice, 8);  // level 0 too, so only the bound is wrong
         fix_index(b);
       }},
      {"sub-brick-table-length",
       [](Bytes& b) {
         put_u32(b, layout_of(b).sections + 4 + 16, 7);  // the table's inner x: 8 becomes 7
         fix_index(b);
       }},
  };
  return all;
}

TEST(GoldenInvalid, EachDamageGivesItsError) {
  const auto rows = read_manifest(kGolden / "invalid" / "manifest.tsv");
  const bool write = std::getenv("BRICKFMT_WRITE_GOLDEN") != nullptr;
  ASSERT_EQ(rows.size(), recipes().size()) << "one manifest line per recipe";
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), 5u) << row[0];
    const std::string& name = row[0];
    SCOPED_TRACE(name);
    const auto recipe = recipes().find(name);
    ASSERT_NE(recipe, recipes().end()) << "no recipe for " << name;
    Bytes made = read_bytes(kGolden / "valid" / row[1]);
    ASSERT_FALSE(made.empty()) << row[1];
    recipe->second(made);
    const fs::path file = kGolden / "invalid" / (name + ".brick");
    if (write) {
      std::ofstream(file, std::ios::binary)
          .write(reinterpret_cast<const char*>(made.data()), static_cast<std::streamsize>(made.size()));
    }
    const Bytes committed = read_bytes(file);
    EXPECT_TRUE(committed == made) << file << " is not what its recipe makes from " << row[1];
    // Where it fails, with which code and message.
    Status s;
    auto r = Reader::open(file.string());
    if (!r) {
      s = r.status();
      EXPECT_EQ(row[2], "open") << "failed at open: " << s.message();
    } else {
      EXPECT_EQ(row[2], "read") << "opened, though the manifest says it fails at open";
      for (std::size_t k = 0; k < r->level_count() && s.is_ok(); ++k) {
        const Vec3u g = r->level(k).brick_grid;
        for (std::uint64_t i = 0; i < product(g) && s.is_ok(); ++i) {
          const Vec3u pos{i % g[0], i / g[0] % g[1], i / g[0] / g[1]};
          Bytes out(r->brick_bytes(k, pos, true));
          s = r->read_brick(k, pos, out, true);
        }
      }
      EXPECT_FALSE(s.is_ok()) << "every brick read without an error";
    }
    EXPECT_STREQ(error_code_name(s.code()), row[3].c_str()) << s.message();
    EXPECT_NE(s.message().find(row[4]), std::string::npos) << "message: " << s.message();
    EXPECT_NE(s.message().find(name + ".brick"), std::string::npos) << "the message names the file: " << s.message();
  }
}

}  // namespace
}  // namespace brickfmt
