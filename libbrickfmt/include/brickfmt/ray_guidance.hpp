// EXPERIMENTAL (docs/ARCHITECTURE.md): render guidance may change in any release.
//
// The parts of a ray-guided renderer (dissertation ch. 3, Algorithm 1) that do
// not depend on how it shades: brick identities, the level-of-detail rule, the
// bounded lock-free set rays report missing bricks into (§3.5.3), and the
// fixed-budget pool of resident bricks paged between frames (§2.2.3).
//
//   brickfmt::BrickPool pool(*source, 0, 1ull << 30, brickfmt::CachePolicy::kFrameAware);
//   brickfmt::MissingBrickSet missing(4096);
//   BRICKFMT_RETURN_IF_ERROR(pool.pin_coarsest());
//   do {
//     render_frame(pool, missing);                // rays: pool.lookup(), missing.insert()
//     auto report = pool.page_in(missing.drain());   // most urgent first
//     pool.end_frame();
//   } while (rays_missed);
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <unordered_map>
#include <vector>

#include "brickfmt/brick_cache.hpp"
#include "brickfmt/brick_source.hpp"
#include "brickfmt/export.hpp"
#include "brickfmt/geometry.hpp"
#include "brickfmt/status.hpp"

namespace brickfmt {

// A brick of any level as one nonzero 64-bit key: (scanline index << 8 | level) + 1.
inline std::uint64_t pack_brick_key(std::size_t level, std::uint64_t index) {
  return ((index << 8) | static_cast<std::uint64_t>(level)) + 1;
}
inline std::size_t brick_key_level(std::uint64_t key) { return static_cast<std::size_t>((key - 1) & 0xffu); }
inline std::uint64_t brick_key_index(std::uint64_t key) { return (key - 1) >> 8; }
inline std::uint64_t brick_scanline_index(const Vec3u& grid, const Vec3u& pos) {
  return pos[0] + grid[0] * (pos[1] + grid[1] * pos[2]);
}

// The brick of a level whose inner cell box holds world point `p` (clamped to
// the brick grid): the cell box of inner voxels [lo, hi) is
// origin + (lo − ½) × spacing to origin + (hi − ½) × spacing.
inline Vec3u brick_containing(const LevelGeometry& lv, const Vec3u& inner, const Vec3d& p) {
  Vec3u pos{};
  for (int a = 0; a < 3; ++a) {
    const double v = (p[a] - lv.origin[a]) / lv.spacing[a] + 0.5;  // in voxel cells from the level's corner
    const double b = v > 0 ? v / static_cast<double>(inner[a]) : 0;
    const auto max = static_cast<double>(lv.brick_grid[a] - 1);
    pos[a] = static_cast<std::uint64_t>(b < max ? b : max);
  }
  return pos;
}
// The world box [lo, hi] of brick `pos`'s inner cells (edge bricks are smaller).
inline void brick_world_box(const LevelGeometry& lv, const Vec3u& inner, const Vec3u& pos, Vec3d* lo, Vec3d* hi) {
  for (int a = 0; a < 3; ++a) {
    const std::uint64_t b = pos[a] * inner[a];
    const std::uint64_t e = b + inner[a] < lv.dims[a] ? b + inner[a] : lv.dims[a];
    (*lo)[a] = lv.origin[a] + (static_cast<double>(b) - 0.5) * lv.spacing[a];
    (*hi)[a] = lv.origin[a] + (static_cast<double>(e) - 0.5) * lv.spacing[a];
  }
}

// The level of detail for a footprint: the coarsest level none of whose axes is
// coarser than max(footprint, that axis's level-0 spacing). A pixel that covers
// `footprint` world units cannot show detail finer than that, and an axis that
// level 0 already samples coarser than the pixel is never made coarser by the
// choice (anisotropic data keeps its few slices while its fine axes coarsen).
class BRICKFMT_API LevelSelector {
 public:
  explicit LevelSelector(std::span<const LevelGeometry> levels);
  std::size_t select(double footprint) const;
  // The smallest footprint at which level k is acceptable (0 for level 0).
  double threshold(std::size_t k) const {
    if (k >= thresholds_.size()) detail::fail_precondition("LevelSelector::threshold: level index outside the file");
    return thresholds_[k];
  }
  std::size_t level_count() const { return thresholds_.size(); }

 private:
  std::vector<double> thresholds_;
};

// A fixed-capacity set of brick keys that many threads insert into without
// locks (open addressing, linear probing, a bounded number of probes). A failed
// insertion is not an error: some missing brick of the frame was recorded, so
// the next frame still makes progress (§3.5.3).
class BRICKFMT_API MissingBrickSet {
 public:
  static constexpr int kMaxProbes = 10;
  explicit MissingBrickSet(std::size_t capacity);  // rounded up to a power of two, ≥ 16
  // True when the key is in the set afterwards; false when the probes found no room.
  bool insert(std::uint64_t key) noexcept;
  // The keys inserted since the last drain, sorted; empties the set. Not concurrent with insert().
  std::vector<std::uint64_t> drain();
  std::size_t capacity() const { return capacity_; }
  std::uint64_t failed_inserts() const { return failed_.load(std::memory_order_relaxed); }

 private:
  std::size_t capacity_;
  std::unique_ptr<std::atomic<std::uint64_t>[]> slots_;
  std::atomic<std::uint64_t> failed_{0};
};

struct PageReport {
  std::uint64_t requested = 0;  // distinct valid keys asked for
  std::uint64_t already_resident = 0;
  std::uint64_t paged = 0;     // bricks loaded
  std::uint64_t deferred = 0;  // not loaded: the budget was full of bricks that could not go
  std::uint64_t evicted = 0;
  std::uint64_t bytes_read = 0;  // stored bytes (from the source's counters)
  std::uint64_t bytes_decoded = 0;
  std::uint64_t pool_bytes_paged = 0;  // float bytes added to the pool
};

// Resident bricks (one component, float, with ghosts) under a byte budget.
// During a frame any number of threads call lookup(); the pool changes only in
// page_in(), between frames, so lookups need no locks. The coarsest level is
// pinned: every ray always has some data to show (Algorithm 1, line 6).
class BRICKFMT_API BrickPool {
 public:
  BrickPool(const BrickSource& source, std::uint32_t component, std::uint64_t budget_bytes, CachePolicy policy);
  ~BrickPool();
  BrickPool(const BrickPool&) = delete;
  BrickPool& operator=(const BrickPool&) = delete;

  // Loads the coarsest level. Errors: kOutOfMemory when it exceeds the budget, and the source's.
  Status pin_coarsest();
  // The voxels of a resident brick (null if not resident); marks it used in this frame.
  const float* lookup(std::size_t k, std::uint64_t index) const noexcept {
    Slot& s = slots_[level_base_[k] + index];
    const float* p = s.data.load(std::memory_order_acquire);
    if (p && s.last_used.load(std::memory_order_relaxed) != frame_)
      s.last_used.store(frame_, std::memory_order_relaxed);
    return p;
  }
  bool resident(std::size_t k, std::uint64_t index) const noexcept {
    return slots_[level_base_[k] + index].data.load(std::memory_order_acquire) != nullptr;
  }
  // Pages in the requested bricks in the order given (the caller's priority;
  // duplicates count once) as far as the budget allows, evicting by the
  // policy: kLru the least recently used; kFrameAware the least recently used
  // among bricks not used in the current frame, else the most recently loaded
  // (so a working set larger than the pool still converges instead of
  // thrashing). Bricks paged in this call are never evicted by it. Invalid keys
  // are ignored. Errors: those of the source.
  Result<PageReport> page_in(std::span<const std::uint64_t> keys);
  // Frame boundary: lookups after it count for the next frame.
  void end_frame() { ++frame_; }
  std::uint32_t frame() const { return frame_; }

  std::uint64_t budget_bytes() const { return budget_; }
  std::uint64_t resident_bytes() const { return resident_bytes_; }
  std::uint64_t resident_bricks() const { return resident_count_; }
  // Distinct bricks looked up while resident in frame `since` or later (the
  // working set; frames count from 1), and their float bytes; also all bricks' float bytes.
  std::uint64_t touched_bricks(std::uint32_t since = 1) const;
  std::uint64_t touched_bytes(std::uint32_t since = 1) const;
  std::uint64_t total_bytes() const;
  std::uint64_t total_bricks() const { return slots_.size(); }
  const BrickSource& source() const { return source_; }
  std::uint32_t component() const { return component_; }

 private:
  // 16 bytes per brick of every level, whether resident or not.
  struct Slot {
    std::atomic<const float*> data{nullptr};
    mutable std::atomic<std::uint32_t> last_used{0};  // frame of the last lookup; 0 = never
    std::uint32_t pinned = 0;
  };
  struct Resident {
    std::unique_ptr<float[]> voxels;
    std::uint64_t floats = 0;
    std::uint64_t loaded_seq = 0;
  };
  Vec3u brick_pos(std::size_t k, std::uint64_t index) const;

  const BrickSource& source_;
  std::uint32_t component_;
  std::uint64_t budget_;
  CachePolicy policy_;
  std::uint32_t frame_ = 1;  // stored in last_used; 0 means never
  std::vector<std::uint64_t> level_base_;
  mutable std::vector<Slot> slots_;
  std::unordered_map<std::uint64_t, Resident> resident_;  // by slot
  std::uint64_t resident_bytes_ = 0, resident_count_ = 0, seq_ = 0;
};

}  // namespace brickfmt
