// The most memory the reading entry points allocate for an untrusted file, as
// functions of what the caller already knows (spec/FORMAT.md §13.1). Every
// count, length and dimension read from a file is checked against the file's
// size before anything is allocated from it, so no file of N bytes makes
// Reader::open allocate more than reader_open_memory_limit(N), and decoding a
// brick allocates no more than brick_decode_memory_limit() of its record.
// The fuzz targets (fuzz/) measure every allocation against these limits.
//
//   const BrickRecord& rec = reader.brick(k, pos);
//   if (reader.brick_bytes(k, pos, true) > my_limit) return refuse();   // the caller's own cap
#pragma once

#include <cstdint>

namespace brickfmt {

// Reader::open of a file whose index is `index_bytes` long (≤ the file size):
// the index itself, its parsed records (at most 96 bytes each per 48 on disk),
// metadata entries (64 bytes per 8 on disk at worst), histograms and sub-brick
// tables (at most 4 bytes per byte on disk), and a fixed 1 MiB.
inline constexpr std::uint64_t reader_open_memory_limit(std::uint64_t index_bytes) {
  return 16 * index_bytes + (std::uint64_t{1} << 20);
}

// Reader::read_brick / read_box / read_stored_bytes of one brick with
// `stored_bytes` on disk and `raw_bytes` = brick_bytes(k, pos, true), besides
// the caller's own output buffer: the stored bytes, up to four scratch buffers
// of at most the decoded size (codec output, unshuffle, crop, read_box's brick)
// and the codec libraries'
// fixed state (bzip2's decoder takes up to 3.7 MB). raw_bytes is known from the
// index before the call and is at most 2^27 voxels × 32 bytes (4 GiB) by the
// format's limits: a caller that reads untrusted files bounds it itself.
inline constexpr std::uint64_t brick_decode_memory_limit(std::uint64_t stored_bytes, std::uint64_t raw_bytes) {
  return stored_bytes + 4 * raw_bytes + (std::uint64_t{8} << 20);
}

}  // namespace brickfmt
