// The superblock and the index: encoding for the writer, validating decoding
// for the reader. Byte layouts are in spec/FORMAT.md §Superblock and §Index.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "brickfmt/format.hpp"
#include "brickfmt/status.hpp"

namespace brickfmt::detail {

inline constexpr std::size_t kSuperblockBytes = 64;
inline constexpr std::uint64_t kPayloadAlignment = 4096;
inline constexpr std::size_t kIndexHeaderBytes = 128;
inline constexpr std::size_t kLevelEntryBytes = 128;
// Metadata limits (spec: Metadata): readers reject longer keys and values, the builder refuses them.
inline constexpr std::size_t kMaxMetadataKeyBytes = 64 * 1024;
inline constexpr std::size_t kMaxMetadataValueBytes = 16 * 1024 * 1024;

struct Superblock {
  std::uint16_t version_major = kFormatVersionMajor;
  std::uint16_t version_minor = kFormatVersionMinor;
  std::uint64_t index_offset = kSuperblockBytes;
  std::uint64_t index_bytes = 0;
  std::uint64_t index_checksum = 0;
  std::uint64_t payload_offset = 0;
  std::uint64_t file_bytes = 0;
};

std::array<std::byte, kSuperblockBytes> encode_superblock(const Superblock& sb);
// Errors: kCorrupt (magic, checksum, offsets), kUnsupported (major version).
Result<Superblock> decode_superblock(std::span<const std::byte> bytes, std::uint64_t file_size);

struct IndexContents {
  FileDescription desc;
  std::vector<BrickRecord> records;                     // level 0 first; scanline within a level
  std::vector<std::uint64_t> level_first_record;        // one per level
  std::vector<std::vector<LevelHistogram>> histograms;  // [level][component]
  std::vector<SubBrickStats> sub_brick_stats;           // index section 1 (format ≥ 1.1)
};

// Extension sections after the metadata (format ≥ 1.1): pinned tags.
inline constexpr std::uint32_t kSectionSubBrickStats = 1;
inline constexpr std::uint32_t kSectionLossy = 2;  // format ≥ 1.2: FileDescription::lossy

inline std::size_t record_bytes(std::uint32_t components) { return 32 + 16 * std::size_t{components}; }

std::vector<std::byte> encode_index(const IndexContents& index);
// Validates every field against the spec and the superblock (offsets inside
// the payload region, lengths within the codec's bound, geometry consistent).
// Errors: kCorrupt, kUnsupported.
Result<IndexContents> decode_index(std::span<const std::byte> bytes, const Superblock& sb);

// Largest stored size a brick of `raw_bytes` may have under any codec.
std::uint64_t max_stored_bytes(std::uint64_t raw_bytes);

}  // namespace brickfmt::detail
