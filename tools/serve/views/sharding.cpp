#include "sharding.hpp"

#include <algorithm>
#include <cstring>

namespace brickserve {

int compressed_morton_bits(const brickfmt::Vec3u& grid) {
  int total = 0;
  for (int d = 0; d < 3; ++d) {
    for (int i = 0; i < 64 && (std::uint64_t{1} << i) < grid[d]; ++i) ++total;
  }
  return total;
}

std::uint64_t compressed_morton_code(const brickfmt::Vec3u& g, const brickfmt::Vec3u& grid) {
  std::uint64_t code = 0;
  int j = 0;
  for (int i = 0; i < 64; ++i) {
    bool any = false;
    for (int d = 0; d < 3; ++d) {
      if ((std::uint64_t{1} << i) < grid[d]) {
        any = true;
        code |= ((g[d] >> i) & 1u) << j;
        ++j;
      }
    }
    if (!any) break;
  }
  return code;
}

namespace {
std::uint32_t rotl32(std::uint32_t x, int r) { return (x << r) | (x >> (32 - r)); }
std::uint32_t fmix32(std::uint32_t h) {
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}
}  // namespace

std::uint64_t murmurhash3_x86_128_low64(std::uint64_t key) {
  // Austin Appleby's MurmurHash3_x86_128 for an 8-byte input: no full
  // 16-byte block, so only the tail (bytes 0..7 → k1, k2) and finalisation.
  const std::uint32_t c1 = 0x239b961bu, c2 = 0xab0e9789u, c3 = 0x38b34ae5u, c4 = 0xa1e38b93u;
  std::uint32_t h1 = 0, h2 = 0, h3 = 0, h4 = 0;
  std::uint32_t k1 = static_cast<std::uint32_t>(key), k2 = static_cast<std::uint32_t>(key >> 32);
  k2 *= c2;
  k2 = rotl32(k2, 16);
  k2 *= c3;
  h2 ^= k2;
  k1 *= c1;
  k1 = rotl32(k1, 15);
  k1 *= c2;
  h1 ^= k1;
  (void)c4;
  const std::uint32_t len = 8;
  h1 ^= len;
  h2 ^= len;
  h3 ^= len;
  h4 ^= len;
  h1 += h2 + h3 + h4;
  h2 += h1;
  h3 += h1;
  h4 += h1;
  h1 = fmix32(h1);
  h2 = fmix32(h2);
  h3 = fmix32(h3);
  h4 = fmix32(h4);
  h1 += h2 + h3 + h4;
  h2 += h1;
  h3 += h1;
  h4 += h1;
  return (static_cast<std::uint64_t>(h2) << 32) | h1;
}

nlohmann::json ShardingSpec::to_json() const {
  return {{"@type", "neuroglancer_uint64_sharded_v1"},
          {"preshift_bits", preshift_bits},
          {"hash", hash == ShardHash::kIdentity ? "identity" : "murmurhash3_x86_128"},
          {"minishard_bits", minishard_bits},
          {"shard_bits", shard_bits},
          {"minishard_index_encoding", gzip_minishard_index ? "gzip" : "raw"},
          {"data_encoding", gzip_data ? "gzip" : "raw"}};
}

std::uint64_t ShardingSpec::hashed(std::uint64_t chunk_id) const {
  const std::uint64_t shifted = preshift_bits >= 64 ? 0 : chunk_id >> preshift_bits;
  return hash == ShardHash::kIdentity ? shifted : murmurhash3_x86_128_low64(shifted);
}

namespace {
std::uint64_t low_bits(std::uint64_t v, int bits) { return bits >= 64 ? v : v & ((std::uint64_t{1} << bits) - 1); }
}  // namespace

std::uint64_t ShardingSpec::minishard_of(std::uint64_t chunk_id) const {
  return low_bits(hashed(chunk_id), minishard_bits);
}

std::uint64_t ShardingSpec::shard_of(std::uint64_t chunk_id) const {
  const std::uint64_t h = hashed(chunk_id);
  return minishard_bits >= 64 ? 0 : low_bits(h >> minishard_bits, shard_bits);
}

std::string ShardingSpec::shard_file_name(std::uint64_t shard) const {
  // The number in lowercase hex (as Neuroglancer's toString(16)), left-padded with
  // zeros to ceil(shard_bits / 4) digits: shard 0 of a 0-bit spec is "0.shard".
  static const char* kHex = "0123456789abcdef";
  std::string s;
  do {
    s.insert(s.begin(), kHex[shard & 15]);
    shard >>= 4;
  } while (shard != 0);
  const std::size_t digits = static_cast<std::size_t>((shard_bits + 3) / 4);
  if (s.size() < digits) s.insert(0, digits - s.size(), '0');
  return s + ".shard";
}

ShardingSpec choose_sharding(const brickfmt::Vec3u& grid, int target_shard_chunk_bits) {
  ShardingSpec s;
  const int total = compressed_morton_bits(grid);
  s.shard_bits = std::max(0, total - target_shard_chunk_bits);
  const int rest = total - s.shard_bits;
  s.preshift_bits = std::min(3, rest);
  s.minishard_bits = rest - s.preshift_bits;
  return s;
}

std::string encode_minishard_index(const std::vector<ShardEntry>& entries) {
  const std::size_t n = entries.size();
  std::vector<std::uint64_t> a(3 * n);
  std::uint64_t prev_id = 0, prev_end = 0;
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = entries[i].chunk_id - prev_id;
    a[n + i] = entries[i].offset - prev_end;
    a[2 * n + i] = entries[i].size;
    prev_id = entries[i].chunk_id;
    prev_end = entries[i].offset + entries[i].size;
  }
  std::string out(a.size() * 8, '\0');
  if (!a.empty()) std::memcpy(out.data(), a.data(), out.size());  // little-endian host
  return out;
}

}  // namespace brickserve
