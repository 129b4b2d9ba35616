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
#include <gtest/gtest.h>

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

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "memory_source.hpp"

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

// ---- §9 keys, NaN, values ---------------------------------------------------------------
u64 load_bits(const u8* p, u64 s) {
  u64 v = 0;
  std::memcpy(&v, p, s);
  return v;
}
u64 order_key(u64 bits, int type) {
  const int w = 8 * kScalarSize[type];
  const u64 sign = u64{1} << (w - 1);
  const u64 mask = w == 64 ? ~u64{0} : (u64{1} << w) - 1;
  if (type_is_float(type)) return (bits & sign) ? (~bits & mask) : (bits | sign);
  if (type_is_signed(type)) return bits ^ sign;
  return bits;
}
bool is_nan(u64 bits, int type) {
  if (type == 8) return (bits & 0x7F800000u) == 0x7F800000u && (bits & 0x007FFFFFu) != 0;
  if (type == 9) return (bits & 0x7FF0000000000000ull) == 0x7FF0000000000000ull && (bits & 0x000FFFFFFFFFFFFFull) != 0;
  return false;
}
double float_value(u64 bits, int type) {
  if (type == 8) return static_cast<double>(std::bit_cast<float>(static_cast<u32>(bits)));
  return std::bit_cast<double>(bits);
}
// Numeric "a < b" (±0 equal for floats); NaN never passed.
bool value_less(u64 a, u64 b, int type) {
  if (type_is_float(type)) return float_value(a, type) < float_value(b, type);
  return order_key(a, type) < order_key(b, type);
}
u32 histogram_bin(u64 bits, int type) {
  const int w = 8 * kScalarSize[type];
  const u64 key = order_key(bits, type);
  return static_cast<u32>(w <= 16 ? key : key >> (w - 16));
}

// ---- §6 level schedule ------------------------------------------------------------------
struct PlannedLevel {
  u64 dims[3], factors[3];
  double spacing[3], origin[3];
};
std::vector<PlannedLevel> plan_schedule(const Header& h) {
  std::vector<PlannedLevel> out;
  PlannedLevel lv{};
  for (int a = 0; a < 3; ++a) {
    lv.dims[a] = h.dims[a];
    lv.factors[a] = 1;
    lv.spacing[a] = h.spacing[a];
    lv.origin[a] = h.origin[a];
  }
  out.push_back(lv);
  auto bricks = [&](const PlannedLevel& l) {
    return ceil_div(l.dims[0], h.inner[0]) * ceil_div(l.dims[1], h.inner[1]) * ceil_div(l.dims[2], h.inner[2]);
  };
  while (bricks(lv) > 1 && out.size() < 192) {
    double finest = INFINITY;
    for (int a = 0; a < 3; ++a)
      if (lv.dims[a] > 1 && lv.spacing[a] < finest) finest = lv.spacing[a];
    const double limit = (finest * std::sqrt(2.0)) * (1.0 + 1e-9);
    bool halve[3];
    for (int a = 0; a < 3; ++a) halve[a] = lv.dims[a] > 1 && lv.spacing[a] <= limit;
    for (int a = 0; a < 3; ++a) {
      if (!halve[a]) continue;
      lv.dims[a] = ceil_div(lv.dims[a], 2);
      lv.factors[a] *= 2;
      lv.spacing[a] = h.spacing[a] * static_cast<double>(lv.factors[a]);
      lv.origin[a] = h.origin[a] + (h.spacing[a] * (static_cast<double>(lv.factors[a]) - 1.0)) / 2.0;
    }
    out.push_back(lv);
  }
  return out;
}

// ---- §11 curves -------------------------------------------------------------------------
using Grid = std::array<u64, 3>;
std::vector<u64> scanline_order(const Grid& g) {
  std::vector<u64> o(g[0] * g[1] * g[2]);
  for (u64 i = 0; i < o.size(); ++i) o[i] = i;
  return o;
}
std::vector<u64> morton_order(const Grid& g) {
  std::vector<std::pair<u64, u64>> coded;
  for (u64 z = 0; z < g[2]; ++z)
    for (u64 y = 0; y < g[1]; ++y)
      for (u64 x = 0; x < g[0]; ++x) {
        u64 code = 0;
        for (int i = 0; i < 21; ++i) {
          code |= ((x >> i) & 1) << (3 * i);
          code |= ((y >> i) & 1) << (3 * i + 1);
          code |= ((z >> i) & 1) << (3 * i + 2);
        }
        coded.emplace_back(code, x + g[0] * (y + g[1] * z));
      }
  std::sort(coded.begin(), coded.end());
  std::vector<u64> o;
  for (const auto& [code, index] : coded) o.push_back(index);
  return o;
}
std::vector<u64> random_order(const Grid& g, u64 seed) {
  std::vector<u64> o = scanline_order(g);
  u64 state = seed;
  auto next = [&state]() {
    state += 0x9E3779B97F4A7C15ull;
    u64 z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  for (u64 i = o.size(); i-- > 1;) std::swap(o[i], o[next() % (i + 1)]);
  return o;
}

struct V3 {
  std::int64_t x, y, z;
};
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 operator-(V3 a) { return {-a.x, -a.y, -a.z}; }
std::int64_t vlen(V3 v) { return std::llabs(v.x + v.y + v.z); }
std::int64_t sign_of(std::int64_t v) { return (v > 0) - (v < 0); }
V3 vsgn(V3 v) { return {sign_of(v.x), sign_of(v.y), sign_of(v.z)}; }
std::int64_t floor_div2(std::int64_t v) { return (v >= 0) ? v / 2 : -((-v + 1) / 2); }
V3 vhalf(V3 v) { return {floor_div2(v.x), floor_div2(v.y), floor_div2(v.z)}; }

// The §11.3 recursion, literally.
void gilbert(V3 p, V3 a, V3 b, V3 c, std::vector<V3>& out) {
  const std::int64_t w = vlen(a), h = vlen(b), d = vlen(c);
  if (w == 0 || h == 0 || d == 0) return;
  const V3 da = vsgn(a), db = vsgn(b), dc = vsgn(c);
  auto row = [&](V3 step, std::int64_t n) {
    V3 q = p;
    for (std::int64_t i = 0; i < n; ++i, q = q + step) out.push_back(q);
  };
  if (h == 1 && d == 1) return row(da, w);
  if (w == 1 && d == 1) return row(db, h);
  if (w == 1 && h == 1) return row(dc, d);
  V3 a2 = vhalf(a), b2 = vhalf(b), c2 = vhalf(c);
  if (vlen(a2) % 2 != 0 && w > 2) a2 = a2 + da;
  if (vlen(b2) % 2 != 0 && h > 2) b2 = b2 + db;
  if (vlen(c2) % 2 != 0 && d > 2) c2 = c2 + dc;
  if (2 * w > 3 * h && 2 * w > 3 * d) {
    gilbert(p, a2, b, c, out);
    gilbert(p + a2, a - a2, b, c, out);
  } else if (3 * h > 4 * d) {
    gilbert(p, b2, c, a2, out);
    gilbert(p + b2, a, b - b2, c, out);
    gilbert(p + (a - da) + (b2 - db), -b2, c, -(a - a2), out);
  } else if (3 * d > 4 * h) {
    gilbert(p, c2, a2, b, out);
    gilbert(p + c2, a, b, c - c2, out);
    gilbert(p + (a - da) + (c2 - dc), -c2, -(a - a2), b, out);
  } else {
    gilbert(p, b2, c2, a2, out);
    gilbert(p + b2, c, a2, b - b2, out);
    gilbert(p + (b2 - db) + (c - dc), a, -b2, -(c - c2), out);
    gilbert(p + (a - da) + b2 + (c - dc), -c, -(a - a2), b - b2, out);
    gilbert(p + (a - da) + (b2 - db), -b2, c2, -(a - a2), out);
  }
}
std::vector<u64> hilbert_order(const Grid& g) {
  const auto gx = static_cast<std::int64_t>(g[0]), gy = static_cast<std::int64_t>(g[1]),
             gz = static_cast<std::int64_t>(g[2]);
  std::vector<V3> pts;
  if (gx >= gy && gx >= gz) {
    gilbert({0, 0, 0}, {gx, 0, 0}, {0, gy, 0}, {0, 0, gz}, pts);
  } else if (gy >= gx && gy >= gz) {
    gilbert({0, 0, 0}, {0, gy, 0}, {gx, 0, 0}, {0, 0, gz}, pts);
  } else {
    gilbert({0, 0, 0}, {0, 0, gz}, {gx, 0, 0}, {0, gy, 0}, pts);
  }
  std::vector<u64> o;
  for (const V3& q : pts)
    o.push_back(static_cast<u64>(q.x) + g[0] * (static_cast<u64>(q.y) + g[1] * static_cast<u64>(q.z)));
  return o;
}
std::vector<u64> curve_order(int layout, const Grid& g, u64 seed) {
  switch (layout) {
    case 0:
      return scanline_order(g);
    case 1:
      return morton_order(g);
    case 2:
      return hilbert_order(g);
    default:
      return random_order(g, seed);
  }
}

// ---- §10 downsampling -------------------------------------------------------------------
// Children of coarse voxel (x,y,z) of level k+1 in level k, in child order (x fastest).
std::vector<u64> children(const Level& fine, const Level& coarse, u64 x, u64 y, u64 z) {
  std::vector<u64> xs, ys, zs;
  auto axis = [&](int a, u64 c, std::vector<u64>& out) {
    if (coarse.factors[a] == fine.factors[a]) {
      out.push_back(c);
    } else {
      out.push_back(2 * c);
      if (2 * c + 1 < fine.dims[a]) out.push_back(2 * c + 1);
    }
  };
  axis(0, x, xs);
  axis(1, y, ys);
  axis(2, z, zs);
  std::vector<u64> out;
  for (u64 cz : zs)
    for (u64 cy : ys)
      for (u64 cx : xs) out.push_back(cx + fine.dims[0] * (cy + fine.dims[1] * cz));
  return out;
}

// §10.2 for one component: `bits` are the children's scalars in child order.
u64 reduce(int filter, const std::vector<u64>& bits, int type) {
  if (filter == 5) return bits[0];
  std::vector<std::pair<u64, u64>> kv;  // (key, bits)
  for (u64 b : bits)
    if (!is_nan(b, type)) kv.emplace_back(order_key(b, type), b);
  if (kv.empty()) return bits[0];
  std::sort(kv.begin(), kv.end());
  if (filter == 2) return kv.front().second;
  if (filter == 3) return kv.back().second;
  if (filter == 1) return kv[(kv.size() - 1) / 2].second;
  // mode: most frequent key, ties to the smallest
  std::size_t best = 0, best_run = 0;
  for (std::size_t i = 0; i < kv.size();) {
    std::size_t j = i;
    while (j < kv.size() && kv[j].first == kv[i].first) ++j;
    if (j - i > best_run) {
      best_run = j - i;
      best = i;
    }
    i = j;
  }
  return kv[best].second;
}

i128 int_value(u64 bits, int type) {
  const int w = 8 * kScalarSize[type];
  if (type_is_signed(type)) {
    const int shift = 64 - w;
    return static_cast<i128>(static_cast<std::int64_t>(bits << shift) >> shift);
  }
  return static_cast<i128>(bits);
}
u64 int_bits(i128 v, int type) {
  const int w = 8 * kScalarSize[type];
  const u64 mask = w == 64 ? ~u64{0} : (u64{1} << w) - 1;
  return static_cast<u64>(v) & mask;
}
// §10.1 integers: the exact footprint mean, ties to even.
i128 round_half_even(i128 sum, i128 n) {
  i128 q = sum / n, r = sum % n;
  if (r < 0) {
    q -= 1;
    r += n;
  }
  if (2 * r > n || (2 * r == n && (q & 1) != 0)) q += 1;
  return q;
}

// ---- helpers over whole levels -----------------------------------------------------------
// Each level's voxels (dims product × voxel bytes), assembled from the decoded inner boxes.
using LevelData = std::vector<Bytes>;

u64 scalar_at(const File& f, const Bytes& level, u64 voxel, u32 comp) {
  return load_bits(level.data() + voxel * f.voxel_bytes() + comp * f.scalar(), f.scalar());
}

// Expected level k (k ≥ 1) from the spec's §10 and the decoded finer levels.
template <class W>
Bytes expected_float_mean(const File& f, const Bytes& level0, std::size_t k) {
  const u64 s = f.scalar();
  const u32 C = f.h.comps;
  // S_0 = level-0 values; S_j from S_{j-1}, children in child order, per plane sequential.
  std::vector<W> sums(f.levels[0].voxels() * C);
  for (u64 i = 0; i < sums.size(); ++i) {
    const u64 b = load_bits(level0.data() + i * s, s);
    sums[i] =
        s == 4 ? static_cast<W>(std::bit_cast<float>(static_cast<u32>(b))) : static_cast<W>(std::bit_cast<double>(b));
  }
  for (std::size_t j = 1; j <= k; ++j) {
    const Level& fine = f.levels[j - 1];
    const Level& coarse = f.levels[j];
    std::vector<W> next(coarse.voxels() * C);
    for (u64 z = 0; z < coarse.dims[2]; ++z)
      for (u64 y = 0; y < coarse.dims[1]; ++y)
        for (u64 x = 0; x < coarse.dims[0]; ++x) {
          const std::vector<u64> ch = children(fine, coarse, x, y, z);
          const u64 per_plane =
              ch.size() / ((coarse.factors[2] != fine.factors[2] && 2 * z + 1 < fine.dims[2]) ? 2 : 1);
          for (u32 c = 0; c < C; ++c) {
            W total{};
            for (u64 p = 0; p < ch.size() / per_plane; ++p) {
              W plane = sums[ch[p * per_plane] * C + c];
              for (u64 i = 1; i < per_plane; ++i) plane = plane + sums[ch[p * per_plane + i] * C + c];
              total = p == 0 ? plane : total + plane;
            }
            next[(x + coarse.dims[0] * (y + coarse.dims[1] * z)) * C + c] = total;
          }
        }
    sums = std::move(next);
  }
  const Level& lv = f.levels[k];
  Bytes out(lv.voxels() * f.voxel_bytes());
  for (u64 z = 0; z < lv.dims[2]; ++z)
    for (u64 y = 0; y < lv.dims[1]; ++y)
      for (u64 x = 0; x < lv.dims[0]; ++x) {
        u64 count = 1;
        const u64 pos[3] = {x, y, z};
        for (int a = 0; a < 3; ++a) {
          const u64 lo = pos[a] * lv.factors[a];
          count *= std::min(lo + lv.factors[a], f.h.dims[a]) - lo;
        }
        const u64 v = x + lv.dims[0] * (y + lv.dims[1] * z);
        for (u32 c = 0; c < C; ++c) {
          const W m = sums[v * C + c] / static_cast<W>(count);
          u8* dst = out.data() + v * f.voxel_bytes() + c * s;
          if (s == 4) {
            const float r = static_cast<float>(m);
            std::memcpy(dst, &r, 4);
          } else {
            const double r = static_cast<double>(m);
            std::memcpy(dst, &r, 8);
          }
        }
      }
  return out;
}

Bytes expected_level(const File& f, const LevelData& data, std::size_t k) {
  const int type = f.h.type;
  const u32 C = f.h.comps;
  const u64 s = f.scalar();
  const Level& lv = f.levels[k];
  if (f.h.downsample == 0 && type == 8) return expected_float_mean<double>(f, data[0], k);
  if (f.h.downsample == 0 && type == 9) return expected_float_mean<long double>(f, data[0], k);
  Bytes out(lv.voxels() * f.voxel_bytes());
  for (u64 z = 0; z < lv.dims[2]; ++z)
    for (u64 y = 0; y < lv.dims[1]; ++y)
      for (u64 x = 0; x < lv.dims[0]; ++x) {
        const u64 v = x + lv.dims[0] * (y + lv.dims[1] * z);
        for (u32 c = 0; c < C; ++c) {
          u64 result = 0;
          if (f.h.downsample == 0) {  // integers: exact mean over the level-0 footprint
            i128 sum = 0, count = 0;
            const Level& l0 = f.levels[0];
            for (u64 zz = z * lv.factors[2]; zz < std::min((z + 1) * lv.factors[2], l0.dims[2]); ++zz)
              for (u64 yy = y * lv.factors[1]; yy < std::min((y + 1) * lv.factors[1], l0.dims[1]); ++yy)
                for (u64 xx = x * lv.factors[0]; xx < std::min((x + 1) * lv.factors[0], l0.dims[0]); ++xx) {
                  sum += int_value(scalar_at(f, data[0], xx + l0.dims[0] * (yy + l0.dims[1] * zz), c), type);
                  ++count;
                }
            result = int_bits(round_half_even(sum, count), type);
          } else {
            std::vector<u64> bits;
            for (u64 child : children(f.levels[k - 1], lv, x, y, z))
              bits.push_back(scalar_at(f, data[k - 1], child, c));
            result = reduce(f.h.downsample, bits, type);
          }
          std::memcpy(out.data() + v * f.voxel_bytes() + c * s, &result, s);
        }
      }
  return out;
}

}  // namespace specreader
}  // namespace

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
