// Whole-file inputs (the reader and views targets): a .brick file as bytes in
// memory. Checksums stop almost every mutation at the first check, so each input
// is read twice: exactly as given (the checksum paths), then with every checksum
// made to match (the superblock's, the index's, and each brick's whose record
// points inside the file), so mutations of fields and payloads reach the
// decoders behind them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "brickfmt/reader.hpp"
#include "codec/checksum.hpp"
#include "format/index_codec.hpp"

namespace brickfmt_fuzz {

inline std::uint64_t load_u64(const std::vector<std::byte>& b, std::size_t at) {
  std::uint64_t v;
  std::memcpy(&v, b.data() + at, 8);
  return v;
}
inline void store_u64(std::vector<std::byte>& b, std::size_t at, std::uint64_t v) { std::memcpy(b.data() + at, &v, 8); }

// Sets the index and superblock checksums to match the bytes (when the index lies in the file).
inline void repair_header_checksums(std::vector<std::byte>& b) {
  using brickfmt::detail::checksum64;
  if (b.size() < 64) return;
  const std::uint64_t index_at = load_u64(b, 16), index_len = load_u64(b, 24);
  if (index_at <= b.size() && index_len <= b.size() - index_at) {
    store_u64(b, 32, checksum64(std::span(b).subspan(index_at, index_len)));
  }
  store_u64(b, 56, checksum64(std::span(b).first(56)));
}

// Repairs every checksum; returns false when the file does not open even then.
inline bool repair_all_checksums(std::vector<std::byte>& b) {
  repair_header_checksums(b);
  auto r = brickfmt::Reader::open(brickfmt::make_memory_file(b));
  if (!r) return false;
  // Records start after the 128-byte index header and the level table (spec §4).
  const std::uint64_t rb = brickfmt::detail::record_bytes(r->description().volume.components);
  std::uint64_t at = load_u64(b, 16) + 128 + 128 * r->level_count();
  for (std::size_t k = 0; k < r->level_count(); ++k) {
    for (const brickfmt::BrickRecord& rec : r->bricks(k)) {
      if (!rec.is_constant()) {
        store_u64(b, at + 16, brickfmt::detail::checksum64(std::span(b).subspan(rec.offset, rec.stored_bytes)));
      }
      at += rb;
    }
  }
  repair_header_checksums(b);
  return true;
}

}  // namespace brickfmt_fuzz
