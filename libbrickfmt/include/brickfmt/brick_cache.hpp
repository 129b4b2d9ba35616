// A byte-budgeted, thread-safe cache of decoded stored bricks (with their ghost
// shells), shared by everything that reads one file: the rebricker, renderers,
// converters reading a .brick back.
//
//   brickfmt::BrickCache cache(reader, 512 << 20, brickfmt::CachePolicy::kFrameAware);
//   auto brick = cache.get(level, {x, y, z});   // Result<std::shared_ptr<const DecodedBrick>>
//   ...
//   cache.end_frame();                           // frame boundary (frame-aware policy)
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "brickfmt/export.hpp"
#include "brickfmt/reader.hpp"
#include "brickfmt/status.hpp"

namespace brickfmt {

enum class CachePolicy : std::uint8_t {
  kLru,         // evict the least recently used brick
  kFrameAware,  // dissertation §2.2.3: least recently used among bricks not used in the
                // current frame; when every cached brick was used in this frame, the most
                // recently used one (so a working set one brick too large does not thrash)
};

struct CacheCounters {
  std::uint64_t hits = 0;
  std::uint64_t misses = 0;
  std::uint64_t bytes_read = 0;     // stored (compressed) bytes read from the file
  std::uint64_t bytes_decoded = 0;  // decoded bytes produced
  std::uint64_t evictions = 0;
};

struct DecodedBrick {
  std::size_t level = 0;
  Vec3u pos{0, 0, 0};
  Vec3u dims{0, 0, 0};          // stored box: inner + 2 × ghost per axis
  std::vector<std::byte> data;  // x fastest, components interleaved
};

class BRICKFMT_API BrickCache {
 public:
  // `budget_bytes` bounds the decoded bytes held (a brick larger than the whole
  // budget is still returned, and dropped at the next eviction).
  BrickCache(const Reader& reader, std::uint64_t budget_bytes, CachePolicy policy);
  ~BrickCache();
  BrickCache(const BrickCache&) = delete;
  BrickCache& operator=(const BrickCache&) = delete;

  // The decoded stored brick. Many threads asking for the same brick at once
  // decode it once; the others wait for it. Errors: those of Reader::read_brick.
  Result<std::shared_ptr<const DecodedBrick>> get(std::size_t level, const Vec3u& pos);
  // Marks a frame boundary for the frame-aware policy (no effect on LRU).
  void end_frame();
  CacheCounters counters() const;
  void reset_counters();
  std::uint64_t resident_bytes() const;
  std::size_t resident_bricks() const;
  const Reader& reader() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace brickfmt
