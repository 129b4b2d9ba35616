// An independent reader of the .brick format, written from spec/FORMAT.md alone (no
// libbrickfmt/src header, none of the library's parsing, codec or curve code), part 1:
// the ID tables (§5), bounds-checked fields (§1), the parsed forms and their parsing,
// and the payload pipeline (§8). Part 2, spec_reader_levels.hpp: keys and values (§9),
// the level schedule (§6), curves (§11), downsampling (§10). Used by spec_reader_test.cpp
// only: everything has internal linkage.
#pragma once

#define XXH_INLINE_ALL
#include <bzlib.h>
#include <lz4.h>
#include <xxhash.h>
#include <zfp.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace {  // everything here has internal linkage
namespace specreader {

static_assert(std::endian::native == std::endian::little, "this reader assumes a little-endian host");

using u8 = std::uint8_t;
using u16 = std::uint16_t;
using u32 = std::uint32_t;
using u64 = std::uint64_t;
using Bytes = std::vector<u8>;
__extension__ typedef __int128 i128;  // GCC/Clang extension; __extension__ silences -Wpedantic
__extension__ typedef unsigned __int128 u128;

// ---- §5 ID tables ---------------------------------------------------------------------
constexpr int kScalarSize[10] = {1, 1, 2, 2, 4, 4, 8, 8, 4, 8};
bool type_is_float(int t) { return t == 8 || t == 9; }
bool type_is_signed(int t) { return t == 1 || t == 3 || t == 5 || t == 7; }

// ---- §1 little-endian fields, bounds-checked -------------------------------------------
class Cursor {
 public:
  Cursor(const u8* p, u64 n) : p_(p), n_(n) {}
  template <class T>
  bool get(T* v) {
    if (n_ - pos_ < sizeof(T)) return false;
    std::memcpy(v, p_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  bool get_bytes(u64 n, std::string* s) {
    if (n_ - pos_ < n) return false;
    s->assign(reinterpret_cast<const char*>(p_ + pos_), n);
    pos_ += n;
    return true;
  }
  u64 pos() const { return pos_; }
  u64 remaining() const { return n_ - pos_; }

 private:
  const u8* p_;
  u64 n_;
  u64 pos_ = 0;
};

u64 xxh3(const u8* p, u64 n) { return XXH3_64bits(p, n); }
u64 ceil_div(u64 a, u64 b) { return a / b + (a % b != 0); }

// ---- parsed forms ----------------------------------------------------------------------
struct Superblock {
  u16 major = 0, minor = 0;
  u32 flags = 0;
  u64 index_offset = 0, index_bytes = 0, index_checksum = 0, payload_offset = 0, file_bytes = 0, super_checksum = 0;
};
struct Header {
  u32 level_count = 0;
  u64 dims[3]{};
  double spacing[3]{}, origin[3]{};
  u32 inner[3]{};
  u8 type = 0, comps = 0, ghost = 0, layout = 0, downsample = 0, codec = 0, reserved8 = 0;
  std::int8_t codec_level = 0;
  u32 record_bytes = 0;
  u64 seed = 0, record_count = 0, reserved64 = 0;
};
struct Level {
  u64 dims[3]{}, factors[3]{};
  double spacing[3]{}, origin[3]{};
  u64 grid[3]{};
  u64 first = 0;
  u64 bricks() const { return grid[0] * grid[1] * grid[2]; }
  u64 voxels() const { return dims[0] * dims[1] * dims[2]; }
};
using Slot = std::array<u8, 8>;
struct Record {
  u64 offset = 0, stored = 0, checksum = 0;
  u8 codec = 0;
  std::int8_t level = 0;
  u8 filters = 0, flags = 0;
  u32 reserved = 0;
  Slot min[4]{}, max[4]{};
};
struct Histogram {
  u32 first_bin = 0;
  u64 nan_count = 0;
  std::vector<u64> counts;
};
struct File {
  Superblock sb;
  Header h;
  std::vector<Level> levels;
  std::vector<Record> records;
  std::vector<std::vector<Histogram>> hist;  // [level][component]
  std::vector<std::pair<std::string, std::string>> metadata;
  struct SubStats {
    u32 inner[3] = {0, 0, 0};
    u32 ghost = 0;
    Bytes records;  // per level, per small brick (scanline): min[c] then max[c], 8 bytes each
  };
  std::vector<SubStats> sub_stats;  // §4.6 section tag 1 (format ≥ 1.1)
  struct Lossy {
    u8 method = 0, bits = 0;
    double nominal = 0, max_error = 0;
    u64 lossy_bricks = 0;
    std::vector<double> level_error;
  };
  bool has_lossy = false;
  Lossy lossy;        // §4.6 section tag 2 (format ≥ 1.2)
  u64 index_end = 0;  // file offset just past the last index byte

  u64 scalar() const { return kScalarSize[h.type]; }
  u64 voxel_bytes() const { return scalar() * h.comps; }
};

struct Brick {
  u64 inner_lo[3], inner_ext[3], stored_ext[3];
  u64 stored_voxels() const { return stored_ext[0] * stored_ext[1] * stored_ext[2]; }
};
// §7: inner box, stored box = inner ± g.
Brick brick_geometry(const File& f, const Level& lv, u64 local) {
  const u64 pos[3] = {local % lv.grid[0], (local / lv.grid[0]) % lv.grid[1], local / lv.grid[0] / lv.grid[1]};
  Brick b{};
  for (int a = 0; a < 3; ++a) {
    b.inner_lo[a] = pos[a] * f.h.inner[a];
    b.inner_ext[a] = std::min<u64>(b.inner_lo[a] + f.h.inner[a], lv.dims[a]) - b.inner_lo[a];
    b.stored_ext[a] = b.inner_ext[a] + 2 * u64{f.h.ghost};
  }
  return b;
}

// Error kinds as the spec names them: corruption, or an unsupported version.
struct ParseError {
  bool unsupported = false;
  std::string what;
  explicit operator bool() const { return !what.empty(); }
};
ParseError corrupt(std::string w) { return {false, std::move(w)}; }

bool is_pow2(u64 v) { return v != 0 && (v & (v - 1)) == 0; }

// §3 and §13.3 S1..S7.
ParseError parse_superblock(const Bytes& file, Superblock* sb) {
  if (file.size() < 64) return corrupt("S1: shorter than 64 bytes");
  if (std::memcmp(file.data(), "BRICKFMT", 8) != 0) return corrupt("S2: magic");
  Cursor c(file.data() + 8, 56);
  c.get(&sb->major);
  c.get(&sb->minor);
  c.get(&sb->flags);
  c.get(&sb->index_offset);
  c.get(&sb->index_bytes);
  c.get(&sb->index_checksum);
  c.get(&sb->payload_offset);
  c.get(&sb->file_bytes);
  c.get(&sb->super_checksum);
  if (sb->major != 1) return {true, "S3: unsupported major version " + std::to_string(sb->major)};
  if (xxh3(file.data(), 56) != sb->super_checksum) return corrupt("S4: superblock checksum");
  if (sb->flags != 0) return corrupt("S5: reserved flags");
  if (sb->file_bytes != file.size()) return corrupt("S6: file_bytes");
  if (sb->index_offset != 64 || sb->index_bytes < 128 || sb->index_bytes > sb->file_bytes - 64 ||
      sb->payload_offset < sb->index_offset + sb->index_bytes || sb->payload_offset > sb->file_bytes)
    return corrupt("S7: offsets");
  return {};
}

// §4 and §13.3 I1..E1.
ParseError parse_file(const Bytes& file, File* f) {
  if (ParseError e = parse_superblock(file, &f->sb)) return e;
  const Superblock& sb = f->sb;
  const u8* index = file.data() + sb.index_offset;
  if (xxh3(index, sb.index_bytes) != sb.index_checksum) return corrupt("I1: index checksum");
  Cursor c(index, sb.index_bytes);

  // §4.1 header
  Header& h = f->h;
  char magic[4];
  for (char& ch : magic) c.get(&ch);
  if (std::memcmp(magic, "BIDX", 4) != 0) return corrupt("H1: index magic");
  c.get(&h.level_count);
  for (auto& v : h.dims) c.get(&v);
  for (auto& v : h.spacing) c.get(&v);
  for (auto& v : h.origin) c.get(&v);
  for (auto& v : h.inner) c.get(&v);
  c.get(&h.type);
  c.get(&h.comps);
  c.get(&h.ghost);
  c.get(&h.layout);
  c.get(&h.downsample);
  c.get(&h.codec);
  c.get(&h.codec_level);
  c.get(&h.reserved8);
  c.get(&h.record_bytes);
  c.get(&h.seed);
  c.get(&h.record_count);
  if (!c.get(&h.reserved64)) return corrupt("H1: short header");
  if (c.pos() != 128) return corrupt("header is not 128 bytes");
  if (h.type > 9 || h.comps < 1 || h.comps > 4 || h.layout > 3 || h.downsample > 5 || h.codec > 5)
    return corrupt("H2: ids");
  if ((h.codec == 0 || h.codec == 5) && h.codec_level != 0) return corrupt("H2: codec level of none/zfp");
  if (h.codec == 5 && (sb.minor < 2 || !type_is_float(h.type))) return corrupt("H2: zfp in this file");
  if (h.reserved8 != 0 || h.reserved64 != 0) return corrupt("H3: reserved header bytes");
  if (h.record_bytes != 32 + 16u * h.comps) return corrupt("H4: record_bytes");
  u128 voxels = 1;
  for (int a = 0; a < 3; ++a) {
    if (h.dims[a] < 1 || h.dims[a] > (u64{1} << 40)) return corrupt("H5: dims");
    if (!(h.spacing[a] > 0) || !std::isfinite(h.spacing[a]) || !std::isfinite(h.origin[a]))
      return corrupt("H5: spacing/origin");
    voxels *= h.dims[a];
    if (h.inner[a] < 1 || h.inner[a] > 4096) return corrupt("H6: brick_inner");
  }
  if (voxels > (u64{1} << 52)) return corrupt("H5: voxel count");
  const u64 g2 = 2 * u64{h.ghost};
  if (h.ghost > 4 || (h.inner[0] + g2) * (h.inner[1] + g2) * (h.inner[2] + g2) > (u64{1} << 27))
    return corrupt("H6: ghost");
  if (h.level_count < 1 || h.level_count > 192) return corrupt("H7: level_count");

  // §4.2 level table
  if (c.remaining() / 128 < h.level_count) return corrupt("L1: level table");
  u64 running = 0;
  for (u32 k = 0; k < h.level_count; ++k) {
    Level lv;
    for (auto& v : lv.dims) c.get(&v);
    for (auto& v : lv.factors) c.get(&v);
    for (auto& v : lv.spacing) c.get(&v);
    for (auto& v : lv.origin) c.get(&v);
    for (auto& v : lv.grid) c.get(&v);
    c.get(&lv.first);
    for (int a = 0; a < 3; ++a) {
      const u64 prev = k == 0 ? 1 : f->levels[k - 1].factors[a];
      if (!is_pow2(lv.factors[a]) || lv.factors[a] < prev || lv.factors[a] > 2 * prev || lv.factors[a] > (u64{1} << 41))
        return corrupt("L2: factors");
      if (lv.dims[a] != ceil_div(h.dims[a], lv.factors[a])) return corrupt("L2: dims");
      if (lv.grid[a] != ceil_div(lv.dims[a], h.inner[a])) return corrupt("L2: grid");
      if (!(lv.spacing[a] > 0) || !std::isfinite(lv.spacing[a]) || !std::isfinite(lv.origin[a]))
        return corrupt("L2: spacing/origin");
    }
    if (k > 0 && std::equal(lv.factors, lv.factors + 3, f->levels[k - 1].factors)) return corrupt("L3: repeat");
    if (lv.first != running) return corrupt("L3: first_record");
    running += lv.bricks();
    f->levels.push_back(lv);
  }
  if (f->levels[0].factors[0] != 1 || f->levels[0].factors[1] != 1 || f->levels[0].factors[2] != 1)
    return corrupt("L4: level 0 factors");
  if (running != h.record_count) return corrupt("L4: record_count");

  // §4.3 brick records
  if (c.remaining() / h.record_bytes < h.record_count) return corrupt("R1: records");
  const u64 s = f->scalar();
  u64 lossy_records = 0;
  for (std::size_t k = 0; k < f->levels.size(); ++k) {
    const Level& lv = f->levels[k];
    for (u64 local = 0; local < lv.bricks(); ++local) {
      Record r;
      c.get(&r.offset);
      c.get(&r.stored);
      c.get(&r.checksum);
      c.get(&r.codec);
      c.get(&r.level);
      c.get(&r.filters);
      c.get(&r.flags);
      c.get(&r.reserved);
      for (u32 j = 0; j < h.comps; ++j) c.get(&r.min[j]);
      for (u32 j = 0; j < h.comps; ++j) c.get(&r.max[j]);
      if (r.codec > 5) return corrupt("R2: codec");
      if (r.reserved != 0 || (r.filters & ~7u) != 0 || (r.flags & ~1u) != 0) return corrupt("R2: reserved bits");
      if ((r.codec == 0 || r.codec == 5) && r.level != 0) return corrupt("R2: codec level of none/zfp");
      const bool lossy_record = r.codec == 5 || (r.filters & 6u) != 0;
      if (lossy_record) {  // R5 (1.2): float types only; zfp without filters; one quantisation width
        if (sb.minor < 2 || !type_is_float(h.type)) return corrupt("R5: lossy record in this file");
        if (r.codec == 5 && r.filters != 0) return corrupt("R5: zfp with filters");
        if ((r.filters & 6u) == 6u) return corrupt("R5: both widths");
        ++lossy_records;
      }
      for (u32 j = 0; j < h.comps; ++j)
        for (u64 b = s; b < 8; ++b)
          if (r.min[j][b] != 0 || r.max[j][b] != 0) return corrupt("R2: slot padding");
      // §8: the length the codec decodes to (quantised: 16·C + voxels·C·w bytes).
      const u64 box = brick_geometry(*f, lv, local).stored_voxels();
      const u64 w = (r.filters & 2u) ? 1 : (r.filters & 4u) ? 2 : 0;
      const u64 raw = w ? 16 * h.comps + box * h.comps * w : box * f->voxel_bytes();
      if (r.flags & 1u) {
        if (r.offset != 0 || r.stored != 0 || r.codec != 0 || r.filters != 0) return corrupt("R3: constant brick");
        for (u32 j = 0; j < h.comps; ++j)
          if (r.min[j] != r.max[j]) return corrupt("R3: constant min != max");
      } else {
        if (r.stored == 0) return corrupt("R4: empty");
        if (r.offset < sb.payload_offset || r.offset > sb.file_bytes || r.stored > sb.file_bytes - r.offset)
          return corrupt("R4: outside the payload region");
        if (r.codec == 0 ? r.stored != raw : r.stored > raw + raw / 100 + 1024) return corrupt("R4: length");
      }
      f->records.push_back(r);
    }
  }

  // R6: no two stored ranges overlap.
  {
    std::vector<std::pair<u64, u64>> spans;
    for (const Record& r : f->records)
      if (!(r.flags & 1u)) spans.emplace_back(r.offset, r.stored);
    std::sort(spans.begin(), spans.end());
    for (std::size_t i = 1; i < spans.size(); ++i)
      if (spans[i - 1].first + spans[i - 1].second > spans[i].first) return corrupt("R6: overlapping payloads");
  }

  // §4.4 histograms
  const u64 bins = s == 1 ? 256 : 65536;
  f->hist.resize(f->levels.size());
  for (auto& per_level : f->hist) {
    per_level.resize(h.comps);
    for (Histogram& hg : per_level) {
      u32 n = 0;
      if (!c.get(&hg.first_bin) || !c.get(&n) || !c.get(&hg.nan_count)) return corrupt("G1: histogram header");
      if (hg.first_bin > bins || n > bins - hg.first_bin || c.remaining() / 8 < n) return corrupt("G1: bin range");
      hg.counts.resize(n);
      for (auto& v : hg.counts) c.get(&v);
    }
  }

  // §4.5 metadata
  u32 entries = 0;
  if (!c.get(&entries) || entries > c.remaining() / 8) return corrupt("M1: entry count");
  for (u32 i = 0; i < entries; ++i) {
    u32 kn = 0, vn = 0;
    std::string key, value;
    if (!c.get(&kn) || kn > 65536 || !c.get_bytes(kn, &key)) return corrupt("M1: key");
    if (!c.get(&vn) || vn > 16777216 || !c.get_bytes(vn, &value)) return corrupt("M1: value");
    f->metadata.emplace_back(std::move(key), std::move(value));
  }
  // §4.6 extension sections (minor ≥ 1): count, then {tag u32, reserved u32, length u64, payload}.
  if (sb.minor >= 1) {
    u32 sections = 0;
    if (!c.get(&sections)) return corrupt("X1: section count");
    for (u32 i = 0; i < sections; ++i) {
      u32 tag = 0, reserved = 0;
      u64 length = 0;
      if (!c.get(&tag) || !c.get(&reserved) || !c.get(&length) || length > c.remaining())
        return corrupt("X1: section header");
      if (reserved != 0) return corrupt("X1: reserved");
      std::string payload;
      c.get_bytes(length, &payload);
      if (tag == 2 && sb.minor >= 2) {  // §4.6 tag 2: lossy coding (an unknown tag before 1.2)
        if (f->has_lossy) return corrupt("X3: two lossy sections");
        if (payload.size() != 32 + 8 * f->levels.size()) return corrupt("X3: lossy section length");
        File::Lossy& l = f->lossy;
        l.method = static_cast<u8>(payload[0]);
        l.bits = static_cast<u8>(payload[1]);
        for (int b = 2; b < 8; ++b)
          if (payload[b] != 0) return corrupt("X3: reserved");
        std::memcpy(&l.nominal, payload.data() + 8, 8);
        std::memcpy(&l.max_error, payload.data() + 16, 8);
        std::memcpy(&l.lossy_bricks, payload.data() + 24, 8);
        l.level_error.resize(f->levels.size());
        std::memcpy(l.level_error.data(), payload.data() + 32, 8 * f->levels.size());
        if (!(l.method == 1 && l.bits == 0) && !(l.method == 2 && (l.bits == 8 || l.bits == 16)))
          return corrupt("X3: method/bits");
        bool ok = std::isfinite(l.nominal) && l.nominal >= 0 && std::isfinite(l.max_error) && l.max_error >= 0;
        if (l.method == 1) ok = ok && l.nominal > 0;
        for (double e : l.level_error) ok = ok && std::isfinite(e) && e >= 0 && e <= l.max_error;
        if (l.method == 1) ok = ok && l.max_error <= l.nominal;
        if (!ok) return corrupt("X3: bounds");
        f->has_lossy = true;
        continue;
      }
      if (tag != 1) continue;  // unknown sections are skipped
      File::SubStats t;
      if (payload.size() < 16) return corrupt("X2: sub-brick header");
      std::memcpy(t.inner, payload.data(), 12);
      std::memcpy(&t.ghost, payload.data() + 12, 4);
      u64 expect = 0;
      for (const Level& lv : f->levels) {
        u64 n = 1;
        for (int a = 0; a < 3; ++a) n *= (lv.dims[a] + t.inner[a] - 1) / t.inner[a];
        expect += n * 16 * h.comps;
      }
      if (payload.size() - 16 != expect) return corrupt("X2: sub-brick table size");
      t.records.resize(expect);
      std::memcpy(t.records.data(), payload.data() + 16, expect);
      f->sub_stats.push_back(std::move(t));
    }
  }
  if (c.remaining() != 0) return corrupt("E1: bytes after the metadata (and sections)");
  if (lossy_records != (f->has_lossy ? f->lossy.lossy_bricks : 0)) return corrupt("X3: lossy brick count");
  f->index_end = sb.index_offset + c.pos();
  return {};
}

// ---- §8 payload pipeline ---------------------------------------------------------------
void unshuffle(const Bytes& in, Bytes& out, u64 s) {
  out = in;
  if (s <= 1 || in.size() < s) return;
  const u64 m = in.size() / s;
  for (u64 b = 0; b < s; ++b)
    for (u64 i = 0; i < m; ++i) out[i * s + b] = in[b * m + i];
}

// §8.5 zfp: u32 stream lengths (one per component), then per component one zfp stream
// with a full header (fixed-accuracy mode, field = the stored box, the component's
// scalars), which decodes into that component of the raw bytes.
std::string decode_zfp(const File& f, const Brick& geo, const u8* src, u64 stored, Bytes* raw_out) {
  const u64 C = f.h.comps;
  if (stored < 4 * C) return "B4: zfp length table";
  u64 total = 4 * C;
  std::vector<u32> lengths(C);
  for (u64 j = 0; j < C; ++j) {
    std::memcpy(&lengths[j], src + 4 * j, 4);
    total += lengths[j];
  }
  if (total != stored) return "B4: zfp lengths";
  u64 at = 4 * C;
  for (u64 j = 0; j < C; ++j) {
    // zfp reads whole 64-bit words and trusts its stream: decode from an aligned copy with
    // a generous zero tail (this reader is for tests; the library sizes it by zfp's maximum).
    std::vector<u64> words(lengths[j] / 8 + 1 + geo.stored_voxels() * 2 + 64, 0);
    std::memcpy(words.data(), src + at, lengths[j]);
    at += lengths[j];
    bitstream* bs = stream_open(words.data(), words.size() * 8);
    zfp_stream* zs = zfp_stream_open(bs);
    zfp_field* field = zfp_field_alloc();
    std::string err;
    if (zfp_read_header(zs, field, ZFP_HEADER_FULL) == 0)
      err = "B4: zfp header";
    else if (field->type != (f.h.type == 8 ? zfp_type_float : zfp_type_double))
      err = "B4: zfp type";
    else if (field->nx != geo.stored_ext[0] || field->ny != geo.stored_ext[1] || field->nz != geo.stored_ext[2] ||
             field->nw != 0)
      err = "B4: zfp extent";
    else if (zfp_stream_compression_mode(zs) != zfp_mode_fixed_accuracy)
      err = "B4: zfp mode";
    if (err.empty()) {
      const std::ptrdiff_t c = static_cast<std::ptrdiff_t>(C);
      const std::ptrdiff_t nx = static_cast<std::ptrdiff_t>(geo.stored_ext[0]),
                           ny = static_cast<std::ptrdiff_t>(geo.stored_ext[1]);
      zfp_field_set_pointer(field, raw_out->data() + j * f.scalar());
      zfp_field_set_stride_3d(field, c, c * nx, c * nx * ny);
      if (zfp_decompress(zs, field) != lengths[j]) err = "B4: zfp stream length";
    }
    zfp_field_free(field);
    zfp_stream_close(zs);
    stream_close(bs);
    if (!err.empty()) return err;
  }
  return "";
}

// The raw bytes of a brick (stored box, x fastest, components interleaved), or an error.
std::string decode_brick(const File& f, const Bytes& file, std::size_t k, u64 local, Bytes* raw_out) {
  const Level& lv = f.levels[k];
  const Record& r = f.records[lv.first + local];
  const u64 full = brick_geometry(f, lv, local).stored_voxels() * f.voxel_bytes();
  raw_out->assign(full, 0);
  if (r.flags & 1u) {  // §9.2: repeat the one voxel
    for (u64 i = 0; i < full; i += f.voxel_bytes())
      for (u32 j = 0; j < f.h.comps; ++j)
        std::memcpy(raw_out->data() + i + j * f.scalar(), r.min[j].data(), f.scalar());
    return "";
  }
  const u8* src = file.data() + r.offset;
  if (xxh3(src, r.stored) != r.checksum) return "B1: checksum";
  const Brick geo = brick_geometry(f, lv, local);
  if (r.codec == 5) return decode_zfp(f, geo, src, r.stored, raw_out);
  const u64 w = (r.filters & 2u) ? 1 : (r.filters & 4u) ? 2 : 0;
  const u64 raw = w ? 16 * f.h.comps + geo.stored_voxels() * f.h.comps * w : full;  // what the codec decodes to
  Bytes filtered(raw);
  switch (r.codec) {
    case 0:
      std::memcpy(filtered.data(), src, raw);
      break;
    case 1:
    case 2: {
      const int n = LZ4_decompress_safe(reinterpret_cast<const char*>(src), reinterpret_cast<char*>(filtered.data()),
                                        static_cast<int>(r.stored), static_cast<int>(raw));
      if (n < 0 || static_cast<u64>(n) != raw) return "B2: lz4 block";
      break;
    }
    case 3: {
      // Exactly one frame, declaring the content size, decoding to exactly raw bytes.
      if (ZSTD_findFrameCompressedSize(src, r.stored) != r.stored) return "B2: not exactly one zstd frame";
      if (ZSTD_getFrameContentSize(src, r.stored) != raw) return "B2: zstd content size";
      const std::size_t n = ZSTD_decompress(filtered.data(), raw, src, r.stored);
      if (ZSTD_isError(n) || n != raw) return "B2: zstd";
      break;
    }
    case 4: {
      bz_stream strm{};
      if (BZ2_bzDecompressInit(&strm, 0, 0) != BZ_OK) return "B2: bzip2 init";
      strm.next_in = const_cast<char*>(reinterpret_cast<const char*>(src));
      strm.avail_in = static_cast<unsigned>(r.stored);
      strm.next_out = reinterpret_cast<char*>(filtered.data());
      strm.avail_out = static_cast<unsigned>(raw);
      const int rc = BZ2_bzDecompress(&strm);
      const bool good = rc == BZ_STREAM_END && strm.avail_out == 0 && strm.avail_in == 0;
      BZ2_bzDecompressEnd(&strm);
      if (!good) return "B2: bzip2 stream";
      break;
    }
    default:
      return "B2: codec";
  }
  Bytes unfiltered;
  if (r.filters & 1u) {
    unshuffle(filtered, unfiltered, w ? w : f.scalar());
  } else {
    unfiltered = std::move(filtered);
  }
  if (!w) {
    *raw_out = std::move(unfiltered);
    return "";
  }
  // §8.6: per component f64 offset and scale, then codes; decoded = offset + (code × scale)
  // in binary64, each operation rounded to nearest, then rounded to the voxel type.
  const u64 n = geo.stored_voxels(), C = f.h.comps;
  raw_out->assign(full, 0);
  for (u64 j = 0; j < C; ++j) {
    double offset, scale;
    std::memcpy(&offset, unfiltered.data() + 16 * j, 8);
    std::memcpy(&scale, unfiltered.data() + 16 * j + 8, 8);
    if (!std::isfinite(offset) || !std::isfinite(scale) || scale < 0) return "B3: scale/offset";
    for (u64 i = 0; i < n; ++i) {
      const u8* q = unfiltered.data() + 16 * C + (i * C + j) * w;
      const u32 code = w == 1 ? q[0] : u32(q[0]) | (u32(q[1]) << 8);
      const double product = static_cast<double>(code) * scale;
      const double value = offset + product;
      u8* out = raw_out->data() + (i * C + j) * f.scalar();
      if (f.h.type == 8) {
        const float v32 = static_cast<float>(value);
        std::memcpy(out, &v32, 4);
      } else {
        std::memcpy(out, &value, 8);
      }
    }
  }
  return "";
}

}  // namespace specreader
}  // namespace
