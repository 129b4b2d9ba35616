#include "format/index_codec.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <string>

#include "codec/checksum.hpp"
#include "codec/payload.hpp"
#include "format/byte_codec.hpp"

namespace brickfmt::detail {
namespace {

constexpr char kSuperMagic[8] = {'B', 'R', 'I', 'C', 'K', 'F', 'M', 'T'};
constexpr char kIndexMagic[4] = {'B', 'I', 'D', 'X'};

std::string at(std::size_t pos) { return " (index byte " + std::to_string(pos) + ")"; }

// An ID or bit this reader does not know: in a file of a newer minor version it is a
// feature added after this reader (spec §1: rejected, reported as unsupported), in
// any other file it is damage.
Status unknown_feature(const FileDescription& d, const std::string& what) {
  if (d.version_minor > kFormatVersionMinor) {
    return unsupported(what + ": not known to this reader of format " + std::to_string(kFormatVersionMajor) + "." +
                       std::to_string(kFormatVersionMinor) + " (the file is " + std::to_string(d.version_major) + "." +
                       std::to_string(d.version_minor) + ", written with a newer feature)");
  }
  return corrupt(what);
}

constexpr std::uint8_t kKnownFilters = kFilterShuffle | kFilterQuantize8 | kFilterQuantize16;
constexpr std::size_t kLossyFixedBytes = 32;

std::string brick_name(std::size_t level, const Vec3u& grid, std::uint64_t local) {
  const std::uint64_t x = local % grid[0];
  const std::uint64_t y = (local / grid[0]) % grid[1];
  const std::uint64_t z = local / grid[0] / grid[1];
  return "level " + std::to_string(level) + " brick (" + std::to_string(x) + "," + std::to_string(y) + "," +
         std::to_string(z) + ")";
}

}  // namespace

std::uint64_t max_stored_bytes(std::uint64_t raw_bytes) {
  // The loosest worst-case expansion among the codecs (bzip2: 1% + 600 bytes);
  // the writer stores a brick raw when compression does not shrink it, so real
  // files stay at or below raw_bytes.
  return raw_bytes + raw_bytes / 100 + 1024;
}

std::array<std::byte, kSuperblockBytes> encode_superblock(const Superblock& sb) {
  ByteWriter w;
  w.put_bytes(std::as_bytes(std::span(kSuperMagic)));
  w.put<std::uint16_t>(sb.version_major);
  w.put<std::uint16_t>(sb.version_minor);
  w.put<std::uint32_t>(0);  // flags: reserved
  w.put<std::uint64_t>(sb.index_offset);
  w.put<std::uint64_t>(sb.index_bytes);
  w.put<std::uint64_t>(sb.index_checksum);
  w.put<std::uint64_t>(sb.payload_offset);
  w.put<std::uint64_t>(sb.file_bytes);
  w.put<std::uint64_t>(checksum64(w.bytes()));
  std::array<std::byte, kSuperblockBytes> out{};
  std::memcpy(out.data(), w.bytes().data(), kSuperblockBytes);
  return out;
}

Result<Superblock> decode_superblock(std::span<const std::byte> bytes, std::uint64_t file_size) {
  if (bytes.size() < kSuperblockBytes) {
    return corrupt("file is " + std::to_string(file_size) + " bytes, shorter than the 64-byte superblock");
  }
  if (std::memcmp(bytes.data(), kSuperMagic, 8) != 0) {
    return corrupt("not a .brick file: bytes 0..7 are not the magic \"BRICKFMT\"");
  }
  ByteReader r(bytes.first(kSuperblockBytes));
  r.skip(8);
  Superblock sb;
  std::uint32_t flags = 0;
  std::uint64_t stored_checksum = 0;
  r.get(&sb.version_major);
  r.get(&sb.version_minor);
  r.get(&flags);
  r.get(&sb.index_offset);
  r.get(&sb.index_bytes);
  r.get(&sb.index_checksum);
  r.get(&sb.payload_offset);
  r.get(&sb.file_bytes);
  r.get(&stored_checksum);
  if (sb.version_major != kFormatVersionMajor) {
    return unsupported("unsupported version " + std::to_string(sb.version_major) + "." +
                       std::to_string(sb.version_minor) + " (this reader knows format " +
                       std::to_string(kFormatVersionMajor) + "." + std::to_string(kFormatVersionMinor) +
                       " and reads every 1.x file)");
  }
  if (checksum64(bytes.first(56)) != stored_checksum) {
    return corrupt("superblock checksum mismatch (bytes 0..55 do not match the checksum at byte 56)");
  }
  if (flags != 0) return corrupt("superblock flags (byte 12) has reserved bits set");
  if (sb.file_bytes != file_size) {
    return corrupt("file is " + std::to_string(file_size) + " bytes but its superblock says " +
                   std::to_string(sb.file_bytes) + " (truncated or appended to)");
  }
  if (sb.index_offset != kSuperblockBytes || sb.index_bytes < kIndexHeaderBytes ||
      sb.index_bytes > file_size - kSuperblockBytes || sb.payload_offset < sb.index_offset + sb.index_bytes ||
      sb.payload_offset > file_size) {
    return corrupt("superblock offsets are inconsistent: index at " + std::to_string(sb.index_offset) + " length " +
                   std::to_string(sb.index_bytes) + ", payloads at " + std::to_string(sb.payload_offset) + ", file " +
                   std::to_string(file_size) + " bytes");
  }
  return sb;
}

std::vector<std::byte> encode_index(const IndexContents& index) {
  const FileDescription& d = index.desc;
  const VolumeDesc& v = d.volume;
  ByteWriter w;
  w.put_bytes(std::as_bytes(std::span(kIndexMagic)));
  w.put<std::uint32_t>(static_cast<std::uint32_t>(d.levels.size()));
  for (auto x : v.dims) w.put<std::uint64_t>(x);
  for (auto x : v.spacing) w.put<double>(x);
  for (auto x : v.origin) w.put<double>(x);
  for (auto x : d.brick_inner) w.put<std::uint32_t>(static_cast<std::uint32_t>(x));
  w.put<std::uint8_t>(static_cast<std::uint8_t>(v.type));
  w.put<std::uint8_t>(static_cast<std::uint8_t>(v.components));
  w.put<std::uint8_t>(static_cast<std::uint8_t>(d.ghost));
  w.put<std::uint8_t>(static_cast<std::uint8_t>(d.layout));
  w.put<std::uint8_t>(static_cast<std::uint8_t>(d.downsample));
  w.put<std::uint8_t>(static_cast<std::uint8_t>(d.codec.id));
  w.put<std::int8_t>(static_cast<std::int8_t>(d.codec.level));
  w.put<std::uint8_t>(0);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(record_bytes(v.components)));
  w.put<std::uint64_t>(d.layout_seed);
  w.put<std::uint64_t>(index.records.size());
  w.put<std::uint64_t>(0);
  for (std::size_t k = 0; k < d.levels.size(); ++k) {
    const LevelGeometry& lv = d.levels[k];
    for (auto x : lv.dims) w.put<std::uint64_t>(x);
    for (auto x : lv.factors) w.put<std::uint64_t>(x);
    for (auto x : lv.spacing) w.put<double>(x);
    for (auto x : lv.origin) w.put<double>(x);
    for (auto x : lv.brick_grid) w.put<std::uint64_t>(x);
    w.put<std::uint64_t>(index.level_first_record[k]);
  }
  const std::size_t scalar = voxel_type_size(v.type);
  for (const BrickRecord& b : index.records) {
    w.put<std::uint64_t>(b.offset);
    w.put<std::uint64_t>(b.stored_bytes);
    w.put<std::uint64_t>(b.checksum);
    w.put<std::uint8_t>(static_cast<std::uint8_t>(b.codec));
    w.put<std::int8_t>(b.codec_level);
    w.put<std::uint8_t>(b.filters);
    w.put<std::uint8_t>(b.flags);
    w.put<std::uint32_t>(0);
    for (std::uint32_t c = 0; c < v.components; ++c) {
      ScalarBits s = b.min[c];
      std::memset(s.bytes.data() + scalar, 0, 8 - scalar);
      w.put_bytes(std::as_bytes(std::span(s.bytes)));
    }
    for (std::uint32_t c = 0; c < v.components; ++c) {
      ScalarBits s = b.max[c];
      std::memset(s.bytes.data() + scalar, 0, 8 - scalar);
      w.put_bytes(std::as_bytes(std::span(s.bytes)));
    }
  }
  for (const auto& per_level : index.histograms) {
    for (const LevelHistogram& h : per_level) {
      w.put<std::uint32_t>(h.first_bin);
      w.put<std::uint32_t>(static_cast<std::uint32_t>(h.counts.size()));
      w.put<std::uint64_t>(h.nan_count);
      for (auto c : h.counts) w.put<std::uint64_t>(c);
    }
  }
  w.put<std::uint32_t>(static_cast<std::uint32_t>(v.metadata.size()));
  for (const auto& [key, value] : v.metadata) {
    w.put_string(key);
    w.put_string(value);
  }
  // Extension sections (1.1): count, then {tag, reserved, length, payload}.
  w.put<std::uint32_t>(static_cast<std::uint32_t>(index.sub_brick_stats.size() + (d.lossy ? 1 : 0)));
  for (const SubBrickStats& t : index.sub_brick_stats) {
    ByteWriter p;
    for (auto x : t.inner) p.put<std::uint32_t>(static_cast<std::uint32_t>(x));
    p.put<std::uint32_t>(t.ghost);
    for (const auto& level : t.levels) {
      for (const BrickMinMax& m : level) {
        for (std::uint32_t c = 0; c < v.components; ++c) p.put_bytes(std::as_bytes(std::span(m.min[c].bytes)));
        for (std::uint32_t c = 0; c < v.components; ++c) p.put_bytes(std::as_bytes(std::span(m.max[c].bytes)));
      }
    }
    w.put<std::uint32_t>(kSectionSubBrickStats);
    w.put<std::uint32_t>(0);
    w.put<std::uint64_t>(p.size());
    w.put_bytes(p.bytes());
  }
  if (d.lossy) {
    const LossyInfo& l = *d.lossy;
    ByteWriter p;
    p.put<std::uint8_t>(static_cast<std::uint8_t>(l.method));
    p.put<std::uint8_t>(l.bits);
    for (int i = 0; i < 6; ++i) p.put<std::uint8_t>(0);
    p.put<double>(l.nominal_bound);
    p.put<double>(l.max_abs_error);
    p.put<std::uint64_t>(l.lossy_bricks);
    for (double e : l.level_max_abs_error) p.put<double>(e);
    w.put<std::uint32_t>(kSectionLossy);
    w.put<std::uint32_t>(0);
    w.put<std::uint64_t>(p.size());
    w.put_bytes(p.bytes());
  }
  return std::move(w.bytes());
}

namespace {

Status decode_header(ByteReader& r, FileDescription& d, std::uint32_t* level_count, std::uint64_t* record_count) {
  char magic[4];
  for (char& c : magic) r.get(&c);
  if (std::memcmp(magic, kIndexMagic, 4) != 0) return corrupt("index does not start with \"BIDX\"" + at(0));
  VolumeDesc& v = d.volume;
  r.get(level_count);
  for (auto& x : v.dims) r.get(&x);
  for (auto& x : v.spacing) r.get(&x);
  for (auto& x : v.origin) r.get(&x);
  for (auto& x : d.brick_inner) {
    std::uint32_t b = 0;
    r.get(&b);
    x = b;
  }
  std::uint8_t type = 0, components = 0, ghost = 0, layout = 0, filter = 0, codec = 0, reserved8 = 0;
  std::int8_t level = 0;
  std::uint32_t rec_bytes = 0;
  std::uint64_t reserved64 = 0;
  r.get(&type);
  r.get(&components);
  r.get(&ghost);
  r.get(&layout);
  r.get(&filter);
  r.get(&codec);
  r.get(&level);
  r.get(&reserved8);
  r.get(&rec_bytes);
  r.get(&d.layout_seed);
  r.get(record_count);
  if (!r.get(&reserved64)) return corrupt("index shorter than its 128-byte header");
  if (!voxel_type_from_id(type, &v.type)) return corrupt("unknown voxel type id " + std::to_string(type) + at(92));
  if (components < 1 || components > 4)
    return corrupt("components must be 1..4, got " + std::to_string(components) + at(93));
  v.components = components;
  if (layout > 3) return corrupt("unknown layout id " + std::to_string(layout) + at(95));
  d.layout = static_cast<Layout>(layout);
  if (filter > 5) return corrupt("unknown downsampling filter id " + std::to_string(filter) + at(96));
  d.downsample = static_cast<DownsampleFilter>(filter);
  if (!codec_id_from_u8(codec, &d.codec.id))
    return unknown_feature(d, "unknown codec id " + std::to_string(codec) + at(97));
  d.codec.level = level;
  if (d.codec.id == CodecId::kZfp && (d.version_minor < 2 || !voxel_type_is_float(v.type))) {
    return corrupt("the header names the zfp codec in a file of format 1." + std::to_string(d.version_minor) +
                   " or of a non-float voxel type" + at(97));
  }
  if ((d.codec.id == CodecId::kNone || d.codec.id == CodecId::kZfp) && level != 0)
    return corrupt(std::string("codec ") + codec_name(d.codec.id) + " with a codec level other than 0" + at(98));
  if (reserved8 != 0 || reserved64 != 0) return corrupt("reserved index header bytes are not zero");
  if (rec_bytes != record_bytes(components)) {
    return corrupt("brick record size " + std::to_string(rec_bytes) + " does not match " +
                   std::to_string(record_bytes(components)) + " for " + std::to_string(components) + " components" +
                   at(100));
  }
  d.ghost = ghost;
  if (Status s = validate_volume_geometry(v.dims, v.spacing, v.origin); !s)
    return corrupt("index header: " + s.message());
  if (Status s = validate_brick_shape(d.brick_inner, d.ghost); !s) return corrupt("index header: " + s.message());
  if (*level_count < 1 || *level_count > kMaxLevels) {
    return corrupt("level count " + std::to_string(*level_count) + " is outside 1.." + std::to_string(kMaxLevels) +
                   at(4));
  }
  return Status::ok();
}

Status decode_levels(ByteReader& r, std::uint32_t level_count, IndexContents& out, std::uint64_t record_count) {
  FileDescription& d = out.desc;
  if (r.remaining() / kLevelEntryBytes < level_count) return corrupt("index too short for its level table");
  std::uint64_t running = 0;
  for (std::uint32_t k = 0; k < level_count; ++k) {
    const std::size_t pos = r.pos();
    LevelGeometry lv;
    std::uint64_t first = 0;
    for (auto& x : lv.dims) r.get(&x);
    for (auto& x : lv.factors) r.get(&x);
    for (auto& x : lv.spacing) r.get(&x);
    for (auto& x : lv.origin) r.get(&x);
    for (auto& x : lv.brick_grid) r.get(&x);
    r.get(&first);
    const std::string where = " in level " + std::to_string(k) + at(pos);
    for (int a = 0; a < 3; ++a) {
      const std::uint64_t prev = k == 0 ? 1 : d.levels[k - 1].factors[a];
      if (!std::has_single_bit(lv.factors[a]) || lv.factors[a] < prev || lv.factors[a] > prev * 2 ||
          lv.factors[a] > kMaxAxisExtent * 2) {
        return corrupt("downsampling factors are not a valid power-of-two progression" + where);
      }
      if (lv.dims[a] != ceil_div(d.volume.dims[a], lv.factors[a])) {
        return corrupt("level dims do not equal ceil(level-0 dims / factors)" + where);
      }
      if (lv.brick_grid[a] != ceil_div(lv.dims[a], d.brick_inner[a])) {
        return corrupt("brick grid does not match the level dims and brick size" + where);
      }
      if (!(lv.spacing[a] > 0) || !std::isfinite(lv.spacing[a]) || !std::isfinite(lv.origin[a])) {
        return corrupt("level spacing or origin is not finite and positive" + where);
      }
    }
    if (k > 0 && lv.factors == d.levels[k - 1].factors) return corrupt("level repeats the previous one" + where);
    if (first != running)
      return corrupt("first brick record " + std::to_string(first) + " should be " + std::to_string(running) + where);
    running += product(lv.brick_grid);  // ≤ 2^52 per level, so no overflow over ≤ 192 levels
    d.levels.push_back(lv);
    out.level_first_record.push_back(first);
  }
  if (d.levels[0].factors != Vec3u{1, 1, 1}) return corrupt("level 0 must have factors 1,1,1");
  if (running != record_count) {
    return corrupt("the levels hold " + std::to_string(running) + " bricks but the header says " +
                   std::to_string(record_count));
  }
  return Status::ok();
}

Status decode_records(ByteReader& r, IndexContents& out, const Superblock& sb, std::uint64_t* lossy_records) {
  const FileDescription& d = out.desc;
  const std::uint32_t comps = d.volume.components;
  const std::size_t scalar = voxel_type_size(d.volume.type);
  const std::size_t rb = record_bytes(comps);
  const std::uint64_t count = out.level_first_record.back() + product(d.levels.back().brick_grid);
  if (r.remaining() / rb < count) {
    return corrupt("index too short for its " + std::to_string(count) + " brick records");
  }
  out.records.resize(count);
  std::size_t level = 0;
  for (std::uint64_t i = 0; i < count; ++i) {
    while (level + 1 < d.levels.size() && i >= out.level_first_record[level + 1]) ++level;
    const LevelGeometry& lv = d.levels[level];
    const std::uint64_t local = i - out.level_first_record[level];
    BrickRecord& b = out.records[i];
    std::uint8_t codec = 0;
    std::uint32_t reserved = 0;
    r.get(&b.offset);
    r.get(&b.stored_bytes);
    r.get(&b.checksum);
    r.get(&codec);
    r.get(&b.codec_level);
    r.get(&b.filters);
    r.get(&b.flags);
    r.get(&reserved);
    for (std::uint32_t c = 0; c < comps; ++c)
      for (auto& x : b.min[c].bytes) r.get(&x);
    for (std::uint32_t c = 0; c < comps; ++c)
      for (auto& x : b.max[c].bytes) r.get(&x);
    auto bad = [&](const std::string& what) { return corrupt(brick_name(level, lv.brick_grid, local) + ": " + what); };
    if (!codec_id_from_u8(codec, &b.codec)) {
      return unknown_feature(d,
                             brick_name(level, lv.brick_grid, local) + ": unknown codec id " + std::to_string(codec));
    }
    if ((b.filters & ~kKnownFilters) != 0 || (b.flags & ~kBrickConstant) != 0) {
      return unknown_feature(d, brick_name(level, lv.brick_grid, local) + ": unknown filter or flag bits are set");
    }
    if (reserved != 0) return bad("reserved record bits are set");
    if ((b.codec == CodecId::kNone || b.codec == CodecId::kZfp) && b.codec_level != 0)
      return bad(std::string("codec ") + codec_name(b.codec) + " with a codec level other than 0");
    const bool quantized = (b.filters & (kFilterQuantize8 | kFilterQuantize16)) != 0;
    if (b.codec == CodecId::kZfp || quantized) {
      // Format 1.2's lossy payloads: float voxels only; zfp takes no filters; one width.
      if (d.version_minor < 2)
        return bad("lossy coding (zfp or quantisation) in a file of format 1." + std::to_string(d.version_minor));
      if (!voxel_type_is_float(d.volume.type)) return bad("lossy coding of a non-float voxel type");
      if (b.codec == CodecId::kZfp && b.filters != 0) return bad("zfp brick with filter bits set");
      if ((b.filters & kFilterQuantize8) && (b.filters & kFilterQuantize16))
        return bad("both quantisation widths are set");
      ++*lossy_records;
    }
    for (std::uint32_t c = 0; c < comps; ++c) {
      for (std::size_t j = scalar; j < 8; ++j) {
        if (b.min[c].bytes[j] != 0 || b.max[c].bytes[j] != 0) return bad("min/max padding bytes are not zero");
      }
    }
    const Vec3u pos{local % lv.brick_grid[0], (local / lv.brick_grid[0]) % lv.brick_grid[1],
                    local / lv.brick_grid[0] / lv.brick_grid[1]};
    const BrickShape shape{d.volume.type, comps, brick_stored_dims(lv.dims, d.brick_inner, d.ghost, pos)};
    const std::uint64_t raw = codec_output_bytes(shape, b.filters);  // what the codec decodes to
    if (b.is_constant()) {
      if (b.offset != 0 || b.stored_bytes != 0 || b.codec != CodecId::kNone || b.filters != 0) {
        return bad("constant brick must have no payload, codec none and no filters");
      }
      if (b.min != b.max) return bad("constant brick has min != max");
      continue;
    }
    if (b.stored_bytes == 0) return bad("non-constant brick has no stored bytes");
    if (b.offset < sb.payload_offset || b.offset > sb.file_bytes || b.stored_bytes > sb.file_bytes - b.offset) {
      return bad("stored bytes [" + std::to_string(b.offset) + ", +" + std::to_string(b.stored_bytes) +
                 ") lie outside the payload region [" + std::to_string(sb.payload_offset) + ", " +
                 std::to_string(sb.file_bytes) + ")");
    }
    if (b.codec == CodecId::kNone ? b.stored_bytes != raw : b.stored_bytes > max_stored_bytes(raw)) {
      return bad("stored length " + std::to_string(b.stored_bytes) + " is impossible for a " + std::to_string(raw) +
                 "-byte brick");
    }
  }
  return Status::ok();
}

Status decode_sub_brick_stats(std::span<const std::byte> payload, IndexContents& out, std::size_t at_pos) {
  const FileDescription& d = out.desc;
  ByteReader r(payload);
  SubBrickStats t;
  std::uint32_t inner[3] = {0, 0, 0};
  if (!r.get(&inner[0]) || !r.get(&inner[1]) || !r.get(&inner[2]) || !r.get(&t.ghost)) {
    return corrupt("sub-brick statistics section too short" + at(at_pos));
  }
  for (int a = 0; a < 3; ++a) {
    if (inner[a] < 1 || inner[a] > d.brick_inner[a])
      return corrupt("sub-brick size is not 1..the stored brick size" + at(at_pos));
    t.inner[a] = inner[a];
  }
  if (t.ghost > kMaxGhost) return corrupt("sub-brick ghost width above 4" + at(at_pos));
  const std::size_t rec = 16 * std::size_t{d.volume.components};
  const std::size_t scalar = voxel_type_size(d.volume.type);
  for (const LevelGeometry& lv : d.levels) {
    const std::uint64_t n = product(brick_grid_for(lv.dims, t.inner));
    if (r.remaining() / rec < n) return corrupt("sub-brick statistics section shorter than its grids" + at(at_pos));
    std::vector<BrickMinMax> level(n);
    for (BrickMinMax& m : level) {
      for (std::uint32_t c = 0; c < d.volume.components; ++c)
        for (auto& x : m.min[c].bytes) r.get(&x);
      for (std::uint32_t c = 0; c < d.volume.components; ++c)
        for (auto& x : m.max[c].bytes) r.get(&x);
      for (std::uint32_t c = 0; c < d.volume.components; ++c)
        for (std::size_t j = scalar; j < 8; ++j)
          if (m.min[c].bytes[j] != 0 || m.max[c].bytes[j] != 0)
            return corrupt("sub-brick min/max padding is not zero" + at(at_pos));
    }
    t.levels.push_back(std::move(level));
  }
  if (r.remaining() != 0) return corrupt("sub-brick statistics section longer than its grids" + at(at_pos));
  out.sub_brick_stats.push_back(std::move(t));
  return Status::ok();
}

// Format ≥ 1.2, tag 2: how the file was coded lossily and its measured error.
Status decode_lossy(std::span<const std::byte> payload, IndexContents& out, std::size_t at_pos) {
  FileDescription& d = out.desc;
  if (d.lossy) return corrupt("a second lossy-coding section" + at(at_pos));
  if (payload.size() != kLossyFixedBytes + 8 * d.levels.size()) {
    return corrupt("lossy-coding section is " + std::to_string(payload.size()) + " bytes, expected " +
                   std::to_string(kLossyFixedBytes + 8 * d.levels.size()) + at(at_pos));
  }
  ByteReader r(payload);
  LossyInfo l;
  std::uint8_t method = 0, reserved = 0, nonzero = 0;
  r.get(&method);
  r.get(&l.bits);
  for (int i = 0; i < 6; ++i) {
    r.get(&reserved);
    nonzero |= reserved;
  }
  r.get(&l.nominal_bound);
  r.get(&l.max_abs_error);
  r.get(&l.lossy_bricks);
  l.level_max_abs_error.resize(d.levels.size());
  for (double& e : l.level_max_abs_error) r.get(&e);
  if (nonzero != 0) return corrupt("lossy-coding section reserved bytes are not zero" + at(at_pos));
  if (method == 1 ? l.bits != 0 : method == 2 ? (l.bits != 8 && l.bits != 16) : true) {
    return corrupt("lossy-coding section: unknown method " + std::to_string(method) + " / width " +
                   std::to_string(l.bits) + at(at_pos));
  }
  l.method = static_cast<LossyMethod>(method);
  auto bad_bound = [](double v) { return !std::isfinite(v) || v < 0; };
  bool bad = bad_bound(l.nominal_bound) || bad_bound(l.max_abs_error) || (method == 1 && !(l.nominal_bound > 0));
  for (double e : l.level_max_abs_error) bad = bad || bad_bound(e) || e > l.max_abs_error;
  if (bad)
    return corrupt("lossy-coding section: a bound is negative, not finite, or above the file's maximum" + at(at_pos));
  // zfp's writer guarantees its tolerance (spec §4.6): a larger measured error is damage.
  if (method == 1 && !(l.max_abs_error <= l.nominal_bound)) {
    return corrupt("lossy-coding section: the measured error " + std::to_string(l.max_abs_error) +
                   " exceeds the zfp tolerance " + std::to_string(l.nominal_bound) + at(at_pos));
  }
  if (l.method == LossyMethod::kZfpAccuracy) d.codec.accuracy = l.nominal_bound;
  d.lossy = std::move(l);
  return Status::ok();
}

// Format ≥ 1.1: extension sections; unknown tags are skipped (their length is checked).
Status decode_sections(ByteReader& r, IndexContents& out) {
  std::uint32_t count = 0;
  if (!r.get(&count) || count > r.remaining() / 16)
    return corrupt("extension section count is impossible" + at(r.pos()));
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::size_t pos = r.pos();
    std::uint32_t tag = 0, reserved = 0;
    std::uint64_t length = 0;
    if (!r.get(&tag) || !r.get(&reserved) || !r.get(&length) || length > r.remaining()) {
      return corrupt("extension section " + std::to_string(i) + " is truncated" + at(pos));
    }
    if (reserved != 0) return corrupt("extension section reserved field is not zero" + at(pos));
    std::span<const std::byte> payload;
    r.get_span(&payload, static_cast<std::size_t>(length));
    if (tag == kSectionSubBrickStats) BRICKFMT_RETURN_IF_ERROR(decode_sub_brick_stats(payload, out, pos));
    // Tag 2 is defined from 1.2 on; in an earlier file it is a tag that file's readers skip.
    if (tag == kSectionLossy && out.desc.version_minor >= 2) BRICKFMT_RETURN_IF_ERROR(decode_lossy(payload, out, pos));
  }
  return Status::ok();
}

Status decode_histograms_and_metadata(ByteReader& r, IndexContents& out) {
  const FileDescription& d = out.desc;
  const std::uint32_t bins = histogram_bin_count(d.volume.type);
  out.histograms.resize(d.levels.size());
  for (std::size_t k = 0; k < d.levels.size(); ++k) {
    out.histograms[k].resize(d.volume.components);
    for (LevelHistogram& h : out.histograms[k]) {
      const std::size_t pos = r.pos();
      std::uint32_t n = 0;
      if (!r.get(&h.first_bin) || !r.get(&n) || !r.get(&h.nan_count))
        return corrupt("index truncated in histograms" + at(pos));
      if (h.first_bin > bins || n > bins - h.first_bin || r.remaining() / 8 < n) {
        return corrupt("histogram of level " + std::to_string(k) + " has an impossible bin range" + at(pos));
      }
      h.counts.resize(n);
      for (auto& c : h.counts) r.get(&c);
    }
  }
  std::uint32_t entries = 0;
  if (!r.get(&entries) || entries > r.remaining() / 8)
    return corrupt("metadata entry count is impossible" + at(r.pos()));
  out.desc.volume.metadata.reserve(entries);  // ≤ remaining / 8: bounded by the index (memory_limits.hpp)
  for (std::uint32_t i = 0; i < entries; ++i) {
    std::string key, value;
    const std::size_t pos = r.pos();
    if (!r.get_string(&key, kMaxMetadataKeyBytes) || !r.get_string(&value, kMaxMetadataValueBytes)) {
      return corrupt("metadata entry " + std::to_string(i) + " is truncated or too long" + at(pos));
    }
    out.desc.volume.metadata.emplace_back(std::move(key), std::move(value));
  }
  if (out.desc.version_minor >= 1) BRICKFMT_RETURN_IF_ERROR(decode_sections(r, out));
  if (r.remaining() != 0)
    return corrupt(std::to_string(r.remaining()) + " unexpected bytes after the metadata" + at(r.pos()));
  return Status::ok();
}

// R6: no two bricks share a stored byte (a writer stores them back to back, §2).
Status check_payload_overlaps(const IndexContents& out) {
  std::vector<std::pair<std::uint64_t, std::uint64_t>> spans;  // (offset, record)
  for (std::uint64_t i = 0; i < out.records.size(); ++i)
    if (!out.records[i].is_constant()) spans.emplace_back(out.records[i].offset, i);
  std::sort(spans.begin(), spans.end());
  auto name = [&](std::uint64_t i) {
    std::size_t k = 0;
    while (k + 1 < out.level_first_record.size() && i >= out.level_first_record[k + 1]) ++k;
    return brick_name(k, out.desc.levels[k].brick_grid, i - out.level_first_record[k]);
  };
  for (std::size_t j = 1; j < spans.size(); ++j) {
    const BrickRecord& a = out.records[spans[j - 1].second];
    if (a.offset + a.stored_bytes > spans[j].first) {  // both lie inside the file: no overflow
      return corrupt(name(spans[j - 1].second) + ": stored bytes [" + std::to_string(a.offset) + ", +" +
                     std::to_string(a.stored_bytes) + ") overlap those of " + name(spans[j].second) + " at offset " +
                     std::to_string(spans[j].first));
    }
  }
  return Status::ok();
}

}  // namespace

Result<IndexContents> decode_index(std::span<const std::byte> bytes, const Superblock& sb) {
  if (checksum64(bytes) != sb.index_checksum) {
    return corrupt("index checksum mismatch (bytes " + std::to_string(sb.index_offset) + ".." +
                   std::to_string(sb.index_offset + sb.index_bytes) + " are damaged)");
  }
  IndexContents out;
  out.desc.version_major = sb.version_major;
  out.desc.version_minor = sb.version_minor;
  ByteReader r(bytes);
  std::uint32_t level_count = 0;
  std::uint64_t record_count = 0;
  BRICKFMT_RETURN_IF_ERROR(decode_header(r, out.desc, &level_count, &record_count));
  BRICKFMT_RETURN_IF_ERROR(decode_levels(r, level_count, out, record_count));
  std::uint64_t lossy_records = 0;
  BRICKFMT_RETURN_IF_ERROR(decode_records(r, out, sb, &lossy_records));
  BRICKFMT_RETURN_IF_ERROR(check_payload_overlaps(out));
  BRICKFMT_RETURN_IF_ERROR(decode_histograms_and_metadata(r, out));
  // X3: lossy bricks come with the section that records their error bound, and it counts them.
  const std::uint64_t claimed = out.desc.lossy ? out.desc.lossy->lossy_bricks : 0;
  if (lossy_records != claimed) {
    return corrupt(std::to_string(lossy_records) + " lossy brick records, but the lossy-coding section " +
                   (out.desc.lossy ? "counts " + std::to_string(claimed) : std::string("is missing")));
  }
  return out;
}

}  // namespace brickfmt::detail
