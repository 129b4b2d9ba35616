// Neuroglancer's sharded chunk storage, "neuroglancer_uint64_sharded_v1"
// (neuroglancer src/datasource/precomputed/sharded.md; chunk ids from
// volume.md "Compressed morton code"): chunk ids, the hash, which shard and
// minishard a chunk lands in, and the encoding of a shard file — a fixed
// shard index of 2^minishard_bits [start, end) pairs, the chunk data, then
// each minishard's index ([3, n] uint64le: delta-coded ids, delta-coded
// offsets from the end of the previous chunk, sizes).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "brickfmt/types.hpp"

namespace brickserve {

// Bits of grid cell `g` interleaved x, y, z from the lowest bit up, skipping
// the bits a dimension never uses (2^i < grid[dim] keeps bit i).
std::uint64_t compressed_morton_code(const brickfmt::Vec3u& g, const brickfmt::Vec3u& grid);
// Σ over dims of the bits that code uses (the width of the largest id).
int compressed_morton_bits(const brickfmt::Vec3u& grid);

// MurmurHash3_x86_128 (seed 0) of the 8 little-endian bytes of `key`; the
// low 8 bytes of the 16-byte result as a little-endian uint64.
std::uint64_t murmurhash3_x86_128_low64(std::uint64_t key);

enum class ShardHash { kIdentity, kMurmurHash3X86_128 };

struct ShardingSpec {
  int preshift_bits = 0;
  int minishard_bits = 0;
  int shard_bits = 0;
  ShardHash hash = ShardHash::kIdentity;
  bool gzip_minishard_index = true;
  bool gzip_data = true;

  nlohmann::json to_json() const;
  std::uint64_t hashed(std::uint64_t chunk_id) const;
  std::uint64_t shard_of(std::uint64_t chunk_id) const;
  std::uint64_t minishard_of(std::uint64_t chunk_id) const;
  // "<shard>.shard": lowercase hex, zero-padded to ceil(shard_bits / 4) digits.
  std::string shard_file_name(std::uint64_t shard) const;
};

// A spec for a grid: chunks whose ids share their high bits share a shard, so
// with the identity hash a shard is a compact block of space; about
// 2^target_shard_chunk_bits chunks per shard and 2^3 chunks per preshifted id.
ShardingSpec choose_sharding(const brickfmt::Vec3u& grid, int target_shard_chunk_bits = 12);

// One chunk placed in a shard: its id and where its (encoded) bytes are,
// relative to the end of the shard index.
struct ShardEntry {
  std::uint64_t chunk_id = 0;
  std::uint64_t offset = 0;  // from the end of the shard index
  std::uint64_t size = 0;
};

// The raw (unencoded) minishard index for `entries`, which must be sorted by
// chunk id and laid out in that order.
std::string encode_minishard_index(const std::vector<ShardEntry>& entries);

}  // namespace brickserve
