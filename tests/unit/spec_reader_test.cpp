// An independent reader of the .brick format, written from spec/FORMAT.md alone (no
// libbrickfmt/src header, none of the library's parsing, codec or curve code). Files are
// built through the public API, then parsed byte by byte with this reader and
// cross-checked against brickfmt::Reader: superblock, checksums, header, level table
// (against the §6 schedule), records, histograms (recomputed), metadata; every brick is
// decoded through the §8 pipeline and compared with Reader::read_brick; ghosts against the
// §7 clamp rule; min/max against §9.1; coarse levels against §10; payload order against §11.
// Lossy files (format 1.2): zfp payloads decoded with libzfp and quantised ones by the
// §8.6 formula, the §4.6 tag-2 bounds checked against the input, min/max and histograms
// against the decoded voxels.
// The reader itself: spec_reader_format.hpp and spec_reader_levels.hpp (tests/support).
#include <gtest/gtest.h>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "memory_source.hpp"
#include "spec_reader_levels.hpp"

namespace brickfmt {
namespace {

using namespace specreader;
using testing::MemorySource;
using testing::TempDir;

Bytes read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

enum class Fill { kSmooth, kSpecials, kLabels, kExtremes, kNoise, kAllNaN };

struct Case {
  const char* name;
  VoxelType type;
  std::uint32_t comps;
  Vec3u dims;
  Vec3d spacing;
  Vec3u inner;
  std::uint32_t ghost;
  const char* codec;
  ShuffleMode shuffle;
  Layout layout;
  std::uint64_t seed;
  DownsampleFilter filter;
  Fill fill;
};

// Volume contents: a smooth field with noise, a constant slab (so that some bricks are
// constant), and per fill the special values the spec talks about.
template <class T>
std::vector<std::byte> fill_volume(const Case& cs) {
  const u64 n = product(cs.dims) * cs.comps;
  std::vector<T> v(n);
  std::mt19937_64 rng(0xB41C + n);
  for (u64 i = 0; i < n; ++i) {
    const u64 voxel = i / cs.comps, c = i % cs.comps;
    const u64 x = voxel % cs.dims[0], y = voxel / cs.dims[0] % cs.dims[1], z = voxel / cs.dims[0] / cs.dims[1];
    const double smooth = 40.0 * std::sin(0.21 * x + 0.5 * c) * std::cos(0.17 * y) + 3.0 * z + 60.0;
    T val;
    if constexpr (std::is_floating_point_v<T>) {
      val = static_cast<T>(smooth + static_cast<double>(rng() % 1000) / 997.0);
    } else {
      val = static_cast<T>(static_cast<std::int64_t>(smooth) + static_cast<std::int64_t>(rng() % 5));
    }
    if (cs.fill == Fill::kLabels) val = static_cast<T>((x / 3 + y / 4 + z / 2 + (rng() % 7 == 0)) % 5);
    if (cs.fill == Fill::kNoise) val = static_cast<T>(rng());
    if (cs.fill == Fill::kExtremes) {
      const u64 r = rng() % 6;
      val = r == 0 ? std::numeric_limits<T>::max() : r == 1 ? std::numeric_limits<T>::lowest() : static_cast<T>(rng());
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (cs.fill == Fill::kSpecials) {
        const u64 r = rng() % 40;
        if (r == 0) val = std::numeric_limits<T>::quiet_NaN();
        if (r == 1) val = -std::numeric_limits<T>::quiet_NaN();
        if (r == 2) val = std::numeric_limits<T>::infinity();
        if (r == 3) val = -std::numeric_limits<T>::infinity();
        if (r == 4) val = T(-0.0);
        if (r == 5) val = T(0.0);
        if (r == 6) val = std::numeric_limits<T>::denorm_min();
        if (r == 7) val = std::numeric_limits<T>::max();
      }
      if (cs.fill == Fill::kAllNaN) val = std::numeric_limits<T>::quiet_NaN();
    }
    // A constant slab in the lowest z planes (not for noise or all-NaN).
    // For float specials the slab is −0, whose mean must stay −0 (§10.1).
    if (z < cs.inner[2] + 1 && y < cs.dims[1] / 2 && cs.fill != Fill::kNoise && cs.fill != Fill::kAllNaN) {
      val = cs.fill == Fill::kSpecials ? T(-0.0) : T(7);
    }
    v[i] = val;
  }
  return testing::to_bytes(v);
}

std::vector<std::byte> make_volume(const Case& cs) {
  switch (cs.type) {
    case VoxelType::kU8:
      return fill_volume<std::uint8_t>(cs);
    case VoxelType::kI8:
      return fill_volume<std::int8_t>(cs);
    case VoxelType::kU16:
      return fill_volume<std::uint16_t>(cs);
    case VoxelType::kI16:
      return fill_volume<std::int16_t>(cs);
    case VoxelType::kU32:
      return fill_volume<std::uint32_t>(cs);
    case VoxelType::kI32:
      return fill_volume<std::int32_t>(cs);
    case VoxelType::kU64:
      return fill_volume<std::uint64_t>(cs);
    case VoxelType::kI64:
      return fill_volume<std::int64_t>(cs);
    case VoxelType::kF32:
      return fill_volume<float>(cs);
    case VoxelType::kF64:
      return fill_volume<double>(cs);
  }
  return {};
}

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

const Metadata kExtraMetadata = {{"converter", "spec_reader_test"},
                                 {"spatial_units", "\xC2\xB5m"},  // "µm": UTF-8
                                 {"empty", ""}};

class SpecReader : public ::testing::TestWithParam<Case> {};

TEST_P(SpecReader, ParsesAndCrossChecksTheLibrary) {
  const Case& cs = GetParam();
  VolumeDesc desc;
  desc.dims = cs.dims;
  desc.type = cs.type;
  desc.components = cs.comps;
  desc.spacing = cs.spacing;
  desc.origin = {-12.5, 3.25, 100.0};
  desc.metadata = {{"source_format", "memory"}};
  const std::vector<std::byte> volume = make_volume(cs);
  MemorySource source(desc, volume);
  BuildOptions opt;
  opt.brick_inner = cs.inner;
  opt.ghost = cs.ghost;
  auto codec = parse_codec_spec(cs.codec);
  ASSERT_TRUE(codec) << codec.status().message();
  opt.chain = make_codec_chain(*codec, cs.shuffle);
  opt.layout = cs.layout;
  opt.layout_seed = cs.seed;
  opt.downsample = cs.filter;
  opt.threads = 3;
  opt.extra_metadata = kExtraMetadata;
  // §4.6: two sub-brick shapes, one with the file's ghost and one without.
  SubBrickShape half;
  for (int a = 0; a < 3; ++a) half.inner[a] = std::max<u64>(1, cs.inner[a] / 2);
  half.ghost = (cs.ghost + 1) % 5;
  opt.sub_brick_stats = {half, {{1, 1, 1}, 0}};
  TempDir dir;
  const std::string path = dir.file("spec.brick");
  auto report = build_file(source, opt, path);
  ASSERT_TRUE(report) << report.status().message();

  // ---- parse with the spec reader
  const Bytes bytes = read_all(path);
  File f;
  const ParseError err = parse_file(bytes, &f);
  ASSERT_FALSE(err) << err.what;
  EXPECT_EQ(f.sb.major, 1);
  EXPECT_EQ(f.sb.minor, 2);
  // §2: padding to a multiple of 4096, zero-filled; payloads back to back.
  EXPECT_EQ(f.index_end, f.sb.index_offset + f.sb.index_bytes);
  EXPECT_EQ(f.sb.payload_offset, (f.index_end + 4095) / 4096 * 4096);
  for (u64 i = f.index_end; i < f.sb.payload_offset; ++i) ASSERT_EQ(bytes[i], 0) << "padding byte " << i;

  // Header against what was asked.
  const Header& h = f.h;
  EXPECT_EQ(h.type, static_cast<u8>(cs.type));
  EXPECT_EQ(h.comps, cs.comps);
  EXPECT_EQ(h.ghost, cs.ghost);
  EXPECT_EQ(h.layout, static_cast<u8>(cs.layout));
  EXPECT_EQ(h.downsample, static_cast<u8>(cs.filter));
  EXPECT_EQ(h.codec, static_cast<u8>(codec->id));
  EXPECT_EQ(h.seed, cs.seed);
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(h.dims[a], cs.dims[a]);
    EXPECT_EQ(h.inner[a], cs.inner[a]);
    EXPECT_EQ(std::bit_cast<u64>(h.spacing[a]), std::bit_cast<u64>(cs.spacing[a]));
    EXPECT_EQ(std::bit_cast<u64>(h.origin[a]), std::bit_cast<u64>(desc.origin[a]));
  }

  // §6: the level table is exactly the schedule, bit for bit; the last level is one brick.
  const auto planned = plan_schedule(h);
  ASSERT_EQ(planned.size(), f.levels.size());
  for (std::size_t k = 0; k < planned.size(); ++k) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(f.levels[k].dims[a], planned[k].dims[a]) << "level " << k;
      EXPECT_EQ(f.levels[k].factors[a], planned[k].factors[a]) << "level " << k;
      EXPECT_EQ(std::bit_cast<u64>(f.levels[k].spacing[a]), std::bit_cast<u64>(planned[k].spacing[a])) << "level " << k;
      EXPECT_EQ(std::bit_cast<u64>(f.levels[k].origin[a]), std::bit_cast<u64>(planned[k].origin[a])) << "level " << k;
    }
  }
  EXPECT_EQ(f.levels.back().bricks(), 1u);

  // §4.5 metadata: the source's, then the extra entries, in order.
  Metadata expected_md = desc.metadata;
  for (const auto& kv : kExtraMetadata) expected_md.push_back(kv);
  ASSERT_EQ(f.metadata.size(), expected_md.size());
  for (std::size_t i = 0; i < expected_md.size(); ++i) EXPECT_EQ(f.metadata[i], expected_md[i]);

  // ---- cross-check with the library's reader
  auto reader = Reader::open(path);
  ASSERT_TRUE(reader) << reader.status().message();
  const Reader& r = *reader;
  EXPECT_EQ(r.file_bytes(), f.sb.file_bytes);
  EXPECT_EQ(r.payload_offset(), f.sb.payload_offset);
  ASSERT_EQ(r.level_count(), f.levels.size());
  EXPECT_EQ(r.description().volume.metadata, expected_md);

  const u64 s = f.scalar(), vb = f.voxel_bytes();
  const int type = h.type;
  LevelData levels(f.levels.size());
  std::map<std::pair<std::size_t, u64>, u64> stored;  // (level, local) → offset of stored bricks
  u64 constant_bricks = 0, raw_fallbacks = 0, compressed = 0, shuffled = 0;
  for (std::size_t k = 0; k < f.levels.size(); ++k) {
    const Level& lv = f.levels[k];
    levels[k].assign(lv.voxels() * vb, 0);
    const auto lib_records = r.bricks(k);
    ASSERT_EQ(lib_records.size(), lv.bricks());
    for (u64 local = 0; local < lv.bricks(); ++local) {
      SCOPED_TRACE("level " + std::to_string(k) + " brick " + std::to_string(local));
      const Record& rec = f.records[lv.first + local];
      const BrickRecord& lib = lib_records[local];
      EXPECT_EQ(lib.offset, rec.offset);
      EXPECT_EQ(lib.stored_bytes, rec.stored);
      EXPECT_EQ(lib.checksum, rec.checksum);
      EXPECT_EQ(static_cast<u8>(lib.codec), rec.codec);
      EXPECT_EQ(lib.codec_level, rec.level);
      EXPECT_EQ(lib.filters, rec.filters);
      EXPECT_EQ(lib.flags, rec.flags);
      for (u32 c = 0; c < h.comps; ++c) {
        EXPECT_EQ(0, std::memcmp(lib.min[c].bytes.data(), rec.min[c].data(), 8));
        EXPECT_EQ(0, std::memcmp(lib.max[c].bytes.data(), rec.max[c].data(), 8));
      }
      // §8.4: this writer never stores more than raw; constant bricks have checksum 0.
      const Brick geo = brick_geometry(f, lv, local);
      const u64 raw_size = geo.stored_voxels() * vb;
      if (rec.flags & 1u) {
        ++constant_bricks;
        EXPECT_EQ(rec.checksum, 0u);
      } else {
        EXPECT_LE(rec.stored, raw_size);
        stored[{k, local}] = rec.offset;
        raw_fallbacks += rec.codec == 0 && codec->id != CodecId::kNone;
        compressed += rec.codec != 0;
        shuffled += (rec.filters & 1u) != 0;
        if (rec.codec == 0) {
          EXPECT_EQ(rec.filters, 0);
          EXPECT_EQ(rec.level, 0);
        }
      }
      if (s == 1) {
        EXPECT_EQ(rec.filters & 1u, 0u) << "no shuffle for 1-byte types";
      }
      if (cs.shuffle == ShuffleMode::kOff) {
        EXPECT_EQ(rec.filters & 1u, 0u);
      }
      if (cs.shuffle == ShuffleMode::kOn && rec.codec != 0 && s > 1) {
        EXPECT_EQ(rec.filters & 1u, 1u);
      }

      // §8: decode with the spec pipeline and compare with the library, byte for byte.
      Bytes raw;
      const std::string derr = decode_brick(f, bytes, k, local, &raw);
      ASSERT_EQ(derr, "");
      ASSERT_EQ(raw.size(), raw_size);
      const Vec3u pos{local % lv.grid[0], local / lv.grid[0] % lv.grid[1], local / lv.grid[0] / lv.grid[1]};
      std::vector<std::byte> lib_raw(r.brick_bytes(k, pos, true));
      ASSERT_TRUE(r.read_brick(k, pos, lib_raw, true));
      ASSERT_EQ(lib_raw.size(), raw.size());
      ASSERT_EQ(0, std::memcmp(lib_raw.data(), raw.data(), raw.size()));

      // §9.1 min/max over the whole stored box; §9.2 constant ⇔ all voxels bitwise equal.
      const u64 nvox = geo.stored_voxels();
      bool all_equal = true;
      for (u64 i = 1; i < nvox && all_equal; ++i) all_equal = std::memcmp(raw.data(), raw.data() + i * vb, vb) == 0;
      EXPECT_EQ(all_equal, (rec.flags & 1u) != 0);
      for (u32 c = 0; c < h.comps; ++c) {
        bool seen = false;
        u64 lo = 0, hi = 0;
        for (u64 i = 0; i < nvox; ++i) {
          const u64 b = load_bits(raw.data() + i * vb + c * s, s);
          if (is_nan(b, type)) continue;
          if (!seen) {
            lo = hi = b;
            seen = true;
          } else {
            if (value_less(b, lo, type)) lo = b;
            if (value_less(hi, b, type)) hi = b;
          }
        }
        if (!seen) lo = hi = load_bits(raw.data() + c * s, s);  // all NaN: the first one
        if (all_equal) lo = hi = load_bits(raw.data() + c * s, s);
        EXPECT_EQ(load_bits(rec.min[c].data(), 8), lo) << "min of component " << c;
        EXPECT_EQ(load_bits(rec.max[c].data(), 8), hi) << "max of component " << c;
      }

      // §7: ghosts clamp; the inner box goes into the level image.
      for (u64 z = 0; z < geo.stored_ext[2]; ++z)
        for (u64 y = 0; y < geo.stored_ext[1]; ++y)
          for (u64 x = 0; x < geo.stored_ext[0]; ++x) {
            const u64 q[3] = {x, y, z};
            u64 src[3];
            bool inner = true;
            for (int a = 0; a < 3; ++a) {
              const std::int64_t v = static_cast<std::int64_t>(geo.inner_lo[a] + q[a]) - h.ghost;
              src[a] = static_cast<u64>(std::clamp<std::int64_t>(v, 0, static_cast<std::int64_t>(lv.dims[a]) - 1));
              inner = inner && q[a] >= h.ghost && q[a] < h.ghost + geo.inner_ext[a];
            }
            if (!inner) continue;
            const u64 at = src[0] + lv.dims[0] * (src[1] + lv.dims[1] * src[2]);
            std::memcpy(levels[k].data() + at * vb,
                        raw.data() + (x + geo.stored_ext[0] * (y + geo.stored_ext[1] * z)) * vb, vb);
          }
    }
  }
  // Ghost voxels: second pass, now that every level image is complete.
  for (std::size_t k = 0; k < f.levels.size(); ++k) {
    const Level& lv = f.levels[k];
    for (u64 local = 0; local < lv.bricks(); ++local) {
      Bytes raw;
      ASSERT_EQ(decode_brick(f, bytes, k, local, &raw), "");
      const Brick geo = brick_geometry(f, lv, local);
      for (u64 z = 0; z < geo.stored_ext[2]; ++z)
        for (u64 y = 0; y < geo.stored_ext[1]; ++y)
          for (u64 x = 0; x < geo.stored_ext[0]; ++x) {
            const u64 q[3] = {x, y, z};
            u64 src[3];
            for (int a = 0; a < 3; ++a) {
              const std::int64_t v = static_cast<std::int64_t>(geo.inner_lo[a] + q[a]) - h.ghost;
              src[a] = static_cast<u64>(std::clamp<std::int64_t>(v, 0, static_cast<std::int64_t>(lv.dims[a]) - 1));
            }
            const u64 at = src[0] + lv.dims[0] * (src[1] + lv.dims[1] * src[2]);
            ASSERT_EQ(0, std::memcmp(levels[k].data() + at * vb,
                                     raw.data() + (x + geo.stored_ext[0] * (y + geo.stored_ext[1] * z)) * vb, vb))
                << "level " << k << " brick " << local << " stored voxel " << x << "," << y << "," << z;
          }
    }
  }
  EXPECT_EQ(constant_bricks, report->constant_bricks);
  if (codec->id != CodecId::kNone && cs.fill != Fill::kNoise && cs.fill != Fill::kAllNaN) {
    EXPECT_GT(compressed, 0u) << "the codec path was not exercised";
  }
  if (cs.shuffle == ShuffleMode::kOn && s > 1) {
    EXPECT_GT(shuffled, 0u) << "the shuffle path was not exercised";
  }
  if (cs.fill == Fill::kNoise) {
    EXPECT_GT(raw_fallbacks, 0u) << "incompressible bricks must be stored raw (§8.4)";
  }
  if (cs.fill == Fill::kAllNaN) {
    EXPECT_EQ(f.sb.payload_offset, f.sb.file_bytes) << "every brick is constant";
  }

  // §4.6: every sub-brick record equals the §9.1 min/max of that small brick's stored box
  // (inner ± its ghost, clamped), recomputed from the decoded level.
  ASSERT_EQ(f.sub_stats.size(), 2u);
  for (const File::SubStats& t : f.sub_stats) {
    u64 at_rec = 0;
    for (std::size_t k = 0; k < f.levels.size(); ++k) {
      const Level& lv = f.levels[k];
      u64 g[3];
      for (int a = 0; a < 3; ++a) g[a] = (lv.dims[a] + t.inner[a] - 1) / t.inner[a];
      for (u64 bz = 0; bz < g[2]; ++bz)
        for (u64 by = 0; by < g[1]; ++by)
          for (u64 bx = 0; bx < g[0]; ++bx, at_rec += 16 * h.comps) {
            const u64 b[3] = {bx, by, bz};
            u64 lo3[3], hi3[3];
            for (int a = 0; a < 3; ++a) {
              const std::int64_t lo = static_cast<std::int64_t>(b[a] * t.inner[a]) - t.ghost;
              const std::int64_t hi =
                  static_cast<std::int64_t>(std::min<u64>((b[a] + 1) * t.inner[a], lv.dims[a])) + t.ghost;
              lo3[a] = static_cast<u64>(std::max<std::int64_t>(lo, 0));
              hi3[a] = static_cast<u64>(std::min<std::int64_t>(hi, static_cast<std::int64_t>(lv.dims[a])));
            }
            for (u32 c = 0; c < h.comps; ++c) {
              bool seen = false, all_equal = true;
              u64 lo = 0, hi = 0, first = 0;
              bool have_first = false;
              const u8* first_voxel = nullptr;
              for (u64 z = lo3[2]; z < hi3[2]; ++z)
                for (u64 y = lo3[1]; y < hi3[1]; ++y)
                  for (u64 x = lo3[0]; x < hi3[0]; ++x) {
                    const u8* vox = levels[k].data() + (x + lv.dims[0] * (y + lv.dims[1] * z)) * vb;
                    if (!first_voxel) first_voxel = vox;
                    all_equal = all_equal && std::memcmp(vox, first_voxel, vb) == 0;
                    const u64 bits = load_bits(vox + c * s, s);
                    if (!have_first) {
                      first = bits;
                      have_first = true;
                    }
                    if (is_nan(bits, type)) continue;
                    if (!seen) {
                      lo = hi = bits;
                      seen = true;
                      continue;
                    }
                    if (value_less(bits, lo, type)) lo = bits;
                    if (value_less(hi, bits, type)) hi = bits;
                  }
              if (!seen || all_equal) lo = hi = first;
              EXPECT_EQ(load_bits(t.records.data() + at_rec + 8 * c, 8), lo)
                  << "sub-brick " << t.inner[0] << "," << t.inner[1] << "," << t.inner[2] << " g" << t.ghost
                  << " level " << k << " brick " << bx << "," << by << "," << bz << " min";
              EXPECT_EQ(load_bits(t.records.data() + at_rec + 8 * (h.comps + c), 8), hi)
                  << "sub-brick level " << k << " brick " << bx << "," << by << "," << bz << " max";
            }
          }
    }
  }

  // Level 0 is the input, byte for byte.
  ASSERT_EQ(levels[0].size(), volume.size());
  EXPECT_EQ(0, std::memcmp(levels[0].data(), volume.data(), volume.size()));

  // §10: every coarse level as the spec defines it (NaN payloads of the mean unspecified).
  for (std::size_t k = 1; k < f.levels.size(); ++k) {
    const Bytes want = expected_level(f, levels, k);
    ASSERT_EQ(want.size(), levels[k].size());
    u64 mismatches = 0;
    for (u64 i = 0; i < want.size() / s; ++i) {
      const u64 a = load_bits(want.data() + i * s, s), b = load_bits(levels[k].data() + i * s, s);
      if (a == b || (h.downsample == 0 && is_nan(a, type) && is_nan(b, type))) continue;
      if (mismatches++ < 5) ADD_FAILURE() << "level " << k << " scalar " << i << ": spec " << a << ", file " << b;
    }
    EXPECT_EQ(mismatches, 0u) << "level " << k;
  }

  // §9.4 histograms: recomputed from each level (every voxel once), and against the library.
  const u32 bins = s == 1 ? 256 : 65536;
  for (std::size_t k = 0; k < f.levels.size(); ++k) {
    for (u32 c = 0; c < h.comps; ++c) {
      std::vector<u64> counts(bins, 0);
      u64 nans = 0;
      for (u64 v = 0; v < f.levels[k].voxels(); ++v) {
        const u64 b = scalar_at(f, levels[k], v, c);
        if (is_nan(b, type)) {
          ++nans;
        } else {
          ++counts[histogram_bin(b, type)];
        }
      }
      const Histogram& hg = f.hist[k][c];
      u64 total = hg.nan_count;
      for (u64 n : hg.counts) total += n;
      EXPECT_EQ(total, f.levels[k].voxels()) << "level " << k;
      EXPECT_EQ(hg.nan_count, nans);
      u32 lo = 0, hi = bins;
      while (lo < hi && counts[lo] == 0) ++lo;
      while (hi > lo && counts[hi - 1] == 0) --hi;
      EXPECT_EQ(hg.first_bin, lo) << "level " << k << " component " << c;
      EXPECT_EQ(hg.counts, std::vector<u64>(counts.begin() + lo, counts.begin() + hi));
      const LevelHistogram& lib = r.histogram(k, c);
      EXPECT_EQ(lib.first_bin, hg.first_bin);
      EXPECT_EQ(lib.counts, hg.counts);
      EXPECT_EQ(lib.nan_count, hg.nan_count);
    }
  }

  // §2/§11: payloads back to back from payload_offset, coarsest level first, curve order.
  std::vector<std::pair<u64, std::pair<std::size_t, u64>>> by_offset;
  for (const auto& [where, offset] : stored) by_offset.push_back({offset, where});
  std::sort(by_offset.begin(), by_offset.end());
  u64 cursor = f.sb.payload_offset;
  std::vector<std::vector<u64>> seen(f.levels.size());
  std::size_t last_level = f.levels.size();
  for (const auto& [offset, where] : by_offset) {
    EXPECT_EQ(offset, cursor);
    cursor += f.records[f.levels[where.first].first + where.second].stored;
    EXPECT_LE(where.first, last_level) << "a finer level before a coarser one";
    last_level = where.first;
    seen[where.first].push_back(where.second);
  }
  EXPECT_EQ(cursor, f.sb.file_bytes);
  for (std::size_t k = 0; k < f.levels.size(); ++k) {
    const Level& lv = f.levels[k];
    std::vector<u64> want;
    for (u64 local : curve_order(h.layout, {lv.grid[0], lv.grid[1], lv.grid[2]}, h.seed))
      if (stored.count({k, local})) want.push_back(local);
    EXPECT_EQ(seen[k], want) << "level " << k << " is not in " << layout_name(cs.layout) << " order";
  }
}

const Case kCases[] = {
    {"u8_lz4_scanline_mean",
     VoxelType::kU8,
     1,
     {37, 29, 23},
     {1, 1, 1},
     {8, 8, 8},
     1,
     "lz4",
     ShuffleMode::kAuto,
     Layout::kScanline,
     0,
     DownsampleFilter::kMean,
     Fill::kSmooth},
    {"i8_lz4hc_morton_mode",
     VoxelType::kI8,
     1,
     {17, 13, 11},
     {1, 1, 1},
     {5, 4, 3},
     2,
     "lz4hc",
     ShuffleMode::kAuto,
     Layout::kMorton,
     0,
     DownsampleFilter::kMode,
     Fill::kLabels},
    {"u16_lz4_hilbert_min_aniso",
     VoxelType::kU16,
     1,
     {64, 64, 3},
     {0.3, 0.3, 5},
     {16, 16, 16},
     1,
     "lz4",
     ShuffleMode::kAuto,
     Layout::kHilbert,
     0,
     DownsampleFilter::kMin,
     Fill::kSmooth},
    {"i16x2_zstd_morton_median",
     VoxelType::kI16,
     2,
     {40, 21, 19},
     {0.5, 0.5, 1.2},
     {16, 8, 4},
     2,
     "zstd:5",
     ShuffleMode::kOn,
     Layout::kMorton,
     0,
     DownsampleFilter::kMedian,
     Fill::kSmooth},
    {"u32x2_bzip2_scanline_mean",
     VoxelType::kU32,
     2,
     {20, 20, 20},
     {1, 1, 1},
     {8, 8, 8},
     3,
     "bzip2:1",
     ShuffleMode::kOn,
     Layout::kScanline,
     0,
     DownsampleFilter::kMean,
     Fill::kExtremes},
    {"i32_zstd_random_nearest_noise",
     VoxelType::kI32,
     1,
     {31, 31, 31},
     {1, 1, 1},
     {16, 16, 16},
     0,
     "zstd:3",
     ShuffleMode::kAuto,
     Layout::kRandom,
     7,
     DownsampleFilter::kNearest,
     Fill::kNoise},
    {"u64x4_none_hilbert_mode",
     VoxelType::kU64,
     4,
     {30, 30, 9},
     {0.3, 0.3, 2},
     {8, 8, 8},
     1,
     "none",
     ShuffleMode::kAuto,
     Layout::kHilbert,
     0,
     DownsampleFilter::kMode,
     Fill::kLabels},
    {"i64_zstd_morton_mean_extremes",
     VoxelType::kI64,
     1,
     {25, 18, 20},
     {1, 1, 1},
     {6, 6, 6},
     0,
     "zstd:1",
     ShuffleMode::kOff,
     Layout::kMorton,
     0,
     DownsampleFilter::kMean,
     Fill::kExtremes},
    {"f32_bzip2_hilbert_mean_specials",
     VoxelType::kF32,
     1,
     {33, 17, 45},
     {1, 1, 1},
     {8, 8, 8},
     1,
     "bzip2:9",
     ShuffleMode::kAuto,
     Layout::kHilbert,
     0,
     DownsampleFilter::kMean,
     Fill::kSpecials},
    {"f32x2_lz4_random_median_specials",
     VoxelType::kF32,
     2,
     {21, 19, 17},
     {1, 2, 1},
     {8, 4, 8},
     2,
     "lz4",
     ShuffleMode::kOn,
     Layout::kRandom,
     99,
     DownsampleFilter::kMedian,
     Fill::kSpecials},
    {"f32_all_nan_nearest",
     VoxelType::kF32,
     1,
     {10, 10, 10},
     {1, 1, 1},
     {4, 4, 4},
     1,
     "lz4",
     ShuffleMode::kAuto,
     Layout::kScanline,
     0,
     DownsampleFilter::kNearest,
     Fill::kAllNaN},
    {"f64x3_lz4hc_random_max_specials",
     VoxelType::kF64,
     3,
     {19, 23, 17},
     {1, 1, 1},
     {7, 5, 6},
     4,
     "lz4hc:4",
     ShuffleMode::kAuto,
     Layout::kRandom,
     12345,
     DownsampleFilter::kMax,
     Fill::kSpecials},
    {"f64_zstd_hilbert_mean_specials",
     VoxelType::kF64,
     1,
     {26, 22, 18},
     {0.7, 0.7, 0.5},
     {8, 8, 8},
     1,
     "zstd:19",
     ShuffleMode::kAuto,
     Layout::kHilbert,
     0,
     DownsampleFilter::kMean,
     Fill::kSpecials},
};

INSTANTIATE_TEST_SUITE_P(Cases, SpecReader, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case>& param_info) {
                           return std::string(param_info.param.name);
                         });

// §15 test vectors, through the spec's own algorithms (and so through this reader's code).
TEST(SpecReaderVectors, ChecksumsKeysAndCurves) {
  EXPECT_EQ(XXH3_64bits("", 0), 0x2D06800538D394C2ull);
  EXPECT_EQ(XXH3_64bits("BRICKFMT", 8), 0x1922727C4B3FF7F1ull);
  EXPECT_EQ(order_key(0x00000000u, 8), 0x80000000u);
  EXPECT_EQ(order_key(0x80000000u, 8), 0x7FFFFFFFu);
  EXPECT_EQ(histogram_bin(0x3F800000u, 8), 0xBF80u);
  EXPECT_EQ(histogram_bin(0xBF800000u, 8), 0x407Fu);
  EXPECT_EQ(histogram_bin(0xFFFFu, 3), 0x7FFFu);
  EXPECT_EQ(histogram_bin(0x80u, 1), 0u);
  EXPECT_EQ(histogram_bin(200u, 0), 200u);
  using O = std::vector<u64>;
  EXPECT_EQ(morton_order({3, 3, 1}), (O{0, 1, 3, 4, 2, 5, 6, 7, 8}));
  EXPECT_EQ(morton_order({4, 2, 2}), (O{0, 1, 4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15}));
  EXPECT_EQ(hilbert_order({2, 2, 2}), (O{0, 2, 6, 4, 5, 7, 3, 1}));
  EXPECT_EQ(hilbert_order({4, 2, 2}), (O{0, 4, 12, 8, 9, 13, 5, 1, 2, 6, 14, 10, 11, 15, 7, 3}));
  EXPECT_EQ(hilbert_order({3, 3, 2}), (O{0, 9, 10, 1, 4, 13, 12, 3, 6, 7, 15, 16, 17, 8, 5, 14, 11, 2}));
  EXPECT_EQ(hilbert_order({5, 3, 1}), (O{0, 5, 10, 11, 6, 1, 2, 3, 8, 7, 12, 13, 14, 9, 4}));
  EXPECT_EQ(random_order({10, 1, 1}, 42), (O{0, 9, 5, 8, 6, 4, 7, 2, 1, 3}));
  EXPECT_EQ(random_order({3, 2, 2}, 0), (O{4, 1, 6, 8, 0, 5, 2, 3, 11, 9, 10, 7}));
  // Larger and flat grids: the spec's recursion against the library's curve (both are
  // permutations; a difference means the spec text or the library is wrong).
  for (const Grid& g : {Grid{7, 5, 3}, Grid{31, 37, 41}, Grid{64, 64, 2}, Grid{100, 3, 57}, Grid{1, 1, 1000}}) {
    EXPECT_EQ(hilbert_order(g), make_brick_order(Layout::kHilbert, g)) << g[0] << "x" << g[1] << "x" << g[2];
    EXPECT_EQ(morton_order(g), make_brick_order(Layout::kMorton, g)) << g[0] << "x" << g[1] << "x" << g[2];
  }
}

// §6 worked examples (64³ bricks): level counts and the coarsest level.
TEST(SpecReaderVectors, WorkedLevelSchedules) {
  struct Example {
    Vec3u dims;
    Vec3d spacing;
    std::size_t levels;
    Vec3u last_dims, last_factors;
  };
  const Example examples[] = {
      {{512, 512, 3172}, {0.7, 0.7, 0.5}, 7, {8, 8, 50}, {64, 64, 64}},
      {{512, 512, 24}, {0.3, 0.3, 5}, 4, {64, 64, 24}, {8, 8, 1}},
      {{256, 256, 256}, {1, 1, 1}, 3, {64, 64, 64}, {4, 4, 4}},
  };
  for (const Example& e : examples) {
    Header h;
    for (int a = 0; a < 3; ++a) {
      h.dims[a] = e.dims[a];
      h.spacing[a] = e.spacing[a];
      h.origin[a] = 0;
      h.inner[a] = 64;
    }
    const auto planned = plan_schedule(h);
    ASSERT_EQ(planned.size(), e.levels);
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(planned.back().dims[a], e.last_dims[a]);
      EXPECT_EQ(planned.back().factors[a], e.last_factors[a]);
    }
    const auto lib = plan_levels(e.dims, e.spacing, {0, 0, 0}, {64, 64, 64});
    ASSERT_EQ(lib.size(), planned.size());
    for (std::size_t k = 0; k < lib.size(); ++k)
      for (int a = 0; a < 3; ++a) {
        EXPECT_EQ(lib[k].dims[a], planned[k].dims[a]);
        EXPECT_EQ(lib[k].spacing[a], planned[k].spacing[a]);
        EXPECT_EQ(lib[k].origin[a], planned[k].origin[a]);
      }
  }
}

// A small uint16 file (9×7×5, 4³ bricks) built through the public API: the raw material
// of the byte-editing tests below.
Bytes build_small_u16(const TempDir& dir, CodecSpec codec) {
  VolumeDesc desc;
  desc.dims = {9, 7, 5};
  desc.type = VoxelType::kU16;
  std::vector<std::uint16_t> v(product(desc.dims));
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint16_t>(i * 37);
  MemorySource source(desc, testing::to_bytes(v));
  BuildOptions opt;
  opt.brick_inner = {4, 4, 4};
  opt.chain.codec = codec;
  EXPECT_TRUE(build_file(source, opt, dir.file("v.brick")));
  return read_all(dir.file("v.brick"));
}

void write_bytes(const std::string& path, const Bytes& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// Recomputes both checksums after an edit.
void reseal(Bytes& b) {
  u64 index_bytes;
  std::memcpy(&index_bytes, b.data() + 24, 8);
  const u64 ic = XXH3_64bits(b.data() + 64, index_bytes);
  std::memcpy(b.data() + 32, &ic, 8);
  const u64 sc = XXH3_64bits(b.data(), 56);
  std::memcpy(b.data() + 56, &sc, 8);
}

// §1 versions and reserved fields: the spec reader and the library agree on what to reject.
TEST(SpecReaderVectors, VersionAndReservedRules) {
  TempDir dir;
  const Bytes good = build_small_u16(dir, CodecSpec{CodecId::kLz4, 0});
  auto write = [&](const Bytes& b) { write_bytes(dir.file("m.brick"), b); };
  File f;
  // Unknown major: unsupported, even though the checksum no longer matches.
  Bytes b = good;
  b[8] = 2;
  ParseError e = parse_file(b, &f);
  EXPECT_TRUE(e.unsupported) << e.what;
  write(b);
  auto r = Reader::open(dir.file("m.brick"));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kUnsupported);
  // Any minor of a known major is accepted.
  b = good;
  b[10] = 7;
  reseal(b);
  f = File{};
  const ParseError minor_error = parse_file(b, &f);
  EXPECT_FALSE(minor_error) << minor_error.what;
  write(b);
  EXPECT_TRUE(Reader::open(dir.file("m.brick")));
  // Reserved bytes: superblock flags, header byte 99, header bytes 120..127, a record's
  // reserved u32, filter bit 3, flag bit 1, a min slot's padding: all rejected as corrupt.
  // (Filter bits 1 and 2, quantisation, exist from 1.2 on: on this uint16 file they are corrupt too.)
  const std::size_t records = 64 + 128 + 128 * f.levels.size();
  for (std::size_t at : {std::size_t{12}, std::size_t{64 + 99}, std::size_t{64 + 127}, records + 28, records + 26,
                         records + 27, records + 32 + 7}) {
    b = good;
    b[at] |= at == records + 26 ? 8 : at == records + 27 ? 2 : 1;
    reseal(b);
    File g;
    const ParseError pe = parse_file(b, &g);
    EXPECT_TRUE(pe && !pe.unsupported) << "byte " << at;
    write(b);
    auto rr = Reader::open(dir.file("m.brick"));
    ASSERT_FALSE(rr) << "byte " << at;
    EXPECT_EQ(rr.status().code(), ErrorCode::kCorrupt) << "byte " << at;
  }
  // Appended and truncated files.
  for (int delta : {+1, -1}) {
    b = good;
    if (delta > 0)
      b.push_back(0);
    else
      b.pop_back();
    File g;
    EXPECT_TRUE(parse_file(b, &g));
    write(b);
    EXPECT_FALSE(Reader::open(dir.file("m.brick")));
  }
}

// Format 1.2 lossy files, read with this reader alone: zfp payloads through libzfp and
// quantised ones through the §8.6 formula must give the library's bytes; every decoded
// voxel must lie within the §4.6 tag-2 bounds of the lossless file's (which the cases
// above check against the spec) — and reach them exactly; min/max (§9.1) and the level
// histograms (§9.4) must describe the decoded voxels.
struct LossyCase {
  const char* name;
  int type;  // 8 or 9
  u32 comps;
  u64 dims[3];
  u32 inner, ghost;
  CodecSpec codec;
  u32 quantize;
  bool specials;
};

template <class T>
std::vector<std::byte> lossy_volume(const LossyCase& lc) {
  const u64 n = lc.dims[0] * lc.dims[1] * lc.dims[2] * lc.comps;
  std::vector<T> v(n);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> noise(-1.0, 1.0);
  for (u64 i = 0; i < n; ++i) {
    const u64 voxel = i / lc.comps, x = voxel % lc.dims[0], y = voxel / lc.dims[0] % lc.dims[1],
              z = voxel / lc.dims[0] / lc.dims[1];
    const double smooth =
        std::sin(0.3 * double(x)) * std::cos(0.2 * double(y)) + 0.05 * double(z) + double(i % lc.comps);
    v[i] = static_cast<T>(x < lc.dims[0] / 2 ? smooth : smooth + 0.01 * noise(rng));
  }
  if (lc.specials) {
    v[0] = std::numeric_limits<T>::quiet_NaN();
    v[n / 2] = std::numeric_limits<T>::infinity();
    v[n - 1] = -std::numeric_limits<T>::infinity();
  }
  std::vector<std::byte> b(n * sizeof(T));
  std::memcpy(b.data(), v.data(), b.size());
  return b;
}

void PrintTo(const LossyCase& c, std::ostream* os) { *os << c.name; }

class SpecReaderLossy : public ::testing::TestWithParam<LossyCase> {};

TEST_P(SpecReaderLossy, DecodesFromTheSpecAndKeepsTheRecordedBounds) {
  const LossyCase& lc = GetParam();
  VolumeDesc desc;
  desc.dims = {lc.dims[0], lc.dims[1], lc.dims[2]};
  desc.type = lc.type == 8 ? VoxelType::kF32 : VoxelType::kF64;
  desc.components = lc.comps;
  const auto data = lc.type == 8 ? lossy_volume<float>(lc) : lossy_volume<double>(lc);
  TempDir dir;
  BuildOptions opt;
  opt.brick_inner = {lc.inner, lc.inner, lc.inner};
  opt.ghost = lc.ghost;
  opt.chain = make_codec_chain(lc.codec, ShuffleMode::kAuto, lc.quantize);
  opt.threads = 2;
  MemorySource lossy_src(desc, data);
  ASSERT_TRUE(build_file(lossy_src, opt, dir.file("lossy.brick")));
  BuildOptions exact = opt;
  exact.chain = CodecChain{};  // lz4, lossless
  MemorySource exact_src(desc, data);
  ASSERT_TRUE(build_file(exact_src, exact, dir.file("exact.brick")));

  const Bytes bytes = read_all(dir.file("lossy.brick"));
  File f;
  const ParseError pe = parse_file(bytes, &f);
  ASSERT_FALSE(pe) << pe.what;
  EXPECT_EQ(f.sb.minor, 2);
  ASSERT_TRUE(f.has_lossy);
  const File::Lossy& l = f.lossy;
  EXPECT_EQ(l.method, lc.quantize ? 2 : 1);
  EXPECT_EQ(l.bits, lc.quantize);
  if (!lc.quantize) {
    EXPECT_EQ(f.h.codec, 5);
    EXPECT_EQ(l.nominal, lc.codec.accuracy);
  }
  auto lib = Reader::open(dir.file("lossy.brick"));
  auto ref = Reader::open(dir.file("exact.brick"));
  ASSERT_TRUE(lib && ref);
  ASSERT_EQ(lib->level_count(), f.levels.size());
  const u64 s = f.scalar(), C = f.h.comps;
  u64 lossy_bricks = 0;
  double file_error = 0;
  for (std::size_t k = 0; k < f.levels.size(); ++k) {
    const Level& lv = f.levels[k];
    std::map<u32, u64> bins[4];
    u64 nans[4] = {0, 0, 0, 0};
    double level_error = 0;
    for (u64 local = 0; local < lv.bricks(); ++local) {
      const Record& r = f.records[lv.first + local];
      const Brick geo = brick_geometry(f, lv, local);
      const Vec3u pos{local % lv.grid[0], local / lv.grid[0] % lv.grid[1], local / lv.grid[0] / lv.grid[1]};
      Bytes mine;
      const std::string err = decode_brick(f, bytes, k, local, &mine);
      ASSERT_EQ(err, "") << "level " << k << " brick " << local;
      std::vector<std::byte> theirs(mine.size()), lossless(mine.size());
      ASSERT_TRUE(lib->read_brick(k, pos, theirs, true));
      ASSERT_TRUE(ref->read_brick(k, pos, lossless, true));
      ASSERT_EQ(std::memcmp(mine.data(), theirs.data(), mine.size()), 0) << "level " << k << " brick " << local;
      const bool is_lossy = r.codec == 5 || (r.filters & 6u) != 0;
      lossy_bricks += is_lossy;
      // Error against the lossless file, per scalar; exact bricks are bit-identical.
      bool special = false;
      for (u64 i = 0; i < geo.stored_voxels() * C; ++i) {
        const u64 a = load_bits(mine.data() + i * s, s);
        const u64 b = load_bits(reinterpret_cast<const u8*>(lossless.data()) + i * s, s);
        const double fb = float_value(b, f.h.type);
        special = special || !std::isfinite(fb);
        if (!is_lossy) {
          ASSERT_EQ(a, b) << "an exact brick differs";
          continue;
        }
        const long double e =
            std::fabs(static_cast<long double>(float_value(a, f.h.type)) - static_cast<long double>(fb));
        ASSERT_LE(e, static_cast<long double>(l.level_error[k]))
            << "level " << k << " brick " << local << " scalar " << i;
        if (!lc.quantize) {
          ASSERT_LE(e, static_cast<long double>(l.nominal));
        }
        level_error = std::max(level_error, static_cast<double>(e));
      }
      if (special) {
        EXPECT_FALSE(is_lossy) << "§8.7: a brick with NaN/±Inf is stored exactly";
      }
      // §9.1 min/max of the decoded stored box; §9.4 histogram of the decoded inner voxels.
      if (!(r.flags & 1u)) {
        for (u64 j = 0; j < C; ++j) {
          bool seen = false;
          u64 lo = 0, hi = 0;
          for (u64 i = 0; i < geo.stored_voxels(); ++i) {
            const u64 v = load_bits(mine.data() + (i * C + j) * s, s);
            if (is_nan(v, f.h.type)) continue;
            if (!seen || value_less(v, lo, f.h.type)) lo = v;
            if (!seen || value_less(hi, v, f.h.type)) hi = v;
            seen = true;
          }
          if (!seen) lo = hi = load_bits(mine.data() + j * s, s);
          EXPECT_EQ(lo, load_bits(r.min[j].data(), s)) << "min, level " << k << " brick " << local;
          EXPECT_EQ(hi, load_bits(r.max[j].data(), s)) << "max, level " << k << " brick " << local;
        }
      }
      const u64 g = f.h.ghost;
      for (u64 z = 0; z < geo.inner_ext[2]; ++z)
        for (u64 y = 0; y < geo.inner_ext[1]; ++y)
          for (u64 x = 0; x < geo.inner_ext[0]; ++x) {
            const u64 i = ((z + g) * geo.stored_ext[1] + (y + g)) * geo.stored_ext[0] + (x + g);
            for (u64 j = 0; j < C; ++j) {
              const u64 v = load_bits(mine.data() + (i * C + j) * s, s);
              if (is_nan(v, f.h.type))
                ++nans[j];
              else
                ++bins[j][histogram_bin(v, f.h.type)];
            }
          }
    }
    EXPECT_EQ(level_error, l.level_error[k]) << "the recorded bound is the measured maximum, level " << k;
    file_error = std::max(file_error, level_error);
    for (u64 j = 0; j < C; ++j) {
      const Histogram& h = f.hist[k][j];
      EXPECT_EQ(h.nan_count, nans[j]);
      std::map<u32, u64> stored;
      for (u64 b = 0; b < h.counts.size(); ++b)
        if (h.counts[b]) stored[h.first_bin + static_cast<u32>(b)] = h.counts[b];
      EXPECT_EQ(stored, bins[j]) << "histogram of level " << k << " component " << j;
    }
  }
  EXPECT_EQ(file_error, l.max_error);
  EXPECT_EQ(lossy_bricks, l.lossy_bricks);
  EXPECT_GT(lossy_bricks, 0u);
}

const LossyCase kLossyCases[] = {
    {"zfp_f32_1e-3", 8, 1, {37, 29, 23}, 8, 1, {CodecId::kZfp, 0, 1e-3}, 0, false},
    {"zfp_f32_specials", 8, 1, {20, 20, 20}, 8, 2, {CodecId::kZfp, 0, 1e-2}, 0, true},
    {"zfp_f64x2_1e-6", 9, 2, {17, 13, 11}, 6, 1, {CodecId::kZfp, 0, 1e-6}, 0, false},
    {"q8_f32_zstd", 8, 1, {31, 17, 19}, 8, 1, {CodecId::kZstd, 3}, 8, true},
    {"q16_f64x3_lz4", 9, 3, {13, 11, 7}, 5, 0, {CodecId::kLz4, 0}, 16, false},
    {"q16_f32_none", 8, 1, {11, 7, 5}, 4, 1, {CodecId::kNone, 0}, 16, false},
};
INSTANTIATE_TEST_SUITE_P(Cases, SpecReaderLossy, ::testing::ValuesIn(kLossyCases),
                         [](const ::testing::TestParamInfo<LossyCase>& p) {
                           std::string n = p.param.name;
                           for (char& ch : n)
                             if (ch == '-' || ch == '.') ch = '_';
                           return n;
                         });

// §1: an unknown codec ID is corruption in a file of this reader's minor version, and
// "unsupported" (a newer feature) in a file of a later minor.
TEST(SpecReaderVectors, UnknownCodecOfANewerMinorIsUnsupported) {
  TempDir dir;
  Bytes b = build_small_u16(dir, CodecSpec{CodecId::kNone, 0});
  File f;
  ASSERT_FALSE(parse_file(b, &f));
  const std::size_t record0 = 64 + 128 + 128 * f.levels.size();
  ASSERT_FALSE(f.records[0].flags & 1u);
  b[record0 + 24] = 6;  // codec 6: not defined in 1.2
  auto reseal_write = [&](Bytes& x, u16 minor) {
    std::memcpy(x.data() + 10, &minor, 2);
    reseal(x);
    write_bytes(dir.file("m.brick"), x);
  };
  reseal_write(b, 2);
  auto r = Reader::open(dir.file("m.brick"));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kCorrupt);
  reseal_write(b, 3);
  r = Reader::open(dir.file("m.brick"));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kUnsupported) << r.status().message();
  // Codec 5 (zfp) in a file that says 1.1 is corruption: 1.1 has no zfp.
  b[record0 + 24] = 5;
  reseal_write(b, 1);
  r = Reader::open(dir.file("m.brick"));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kCorrupt);
}

}  // namespace
}  // namespace brickfmt
