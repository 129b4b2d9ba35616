// Level choice, the missing-brick set and the brick pool of a ray-guided renderer.
#include "brickfmt/ray_guidance.hpp"
#include "core/api_errors.hpp"
#include "core/tsan_handoff.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <string>

namespace brickfmt {

LevelSelector::LevelSelector(std::span<const LevelGeometry> levels) {
  thresholds_.reserve(levels.size());
  for (const LevelGeometry& lv : levels) {
    double t = 0;
    for (int a = 0; a < 3; ++a)
      if (lv.factors[a] > 1) t = std::max(t, lv.spacing[a]);  // only axes this level made coarser count
    // Levels are monotone; keep the thresholds so, whatever rounding did.
    if (!thresholds_.empty()) t = std::max(t, thresholds_.back());
    thresholds_.push_back(t);
  }
  if (thresholds_.empty()) thresholds_.push_back(0);
}

std::size_t LevelSelector::select(double footprint) const {
  // The first threshold above the footprint, minus one (thresholds_[0] is 0).
  const auto it = std::upper_bound(thresholds_.begin() + 1, thresholds_.end(), footprint);
  return static_cast<std::size_t>(it - thresholds_.begin()) - 1;
}

namespace {
std::uint64_t mix(std::uint64_t x) {  // splitmix64's finaliser: neighbouring bricks spread over the table
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
}  // namespace

MissingBrickSet::MissingBrickSet(std::size_t capacity)
    : capacity_(std::bit_ceil(std::max<std::size_t>(capacity, 16))),
      slots_(std::make_unique<std::atomic<std::uint64_t>[]>(capacity_)) {
  for (std::size_t i = 0; i < capacity_; ++i) slots_[i].store(0, std::memory_order_relaxed);
}

bool MissingBrickSet::insert(std::uint64_t key) noexcept {
  const std::size_t mask = capacity_ - 1;
  std::size_t at = static_cast<std::size_t>(mix(key)) & mask;
  for (int probe = 0; probe < kMaxProbes; ++probe, at = (at + 1) & mask) {
    std::uint64_t cur = slots_[at].load(std::memory_order_relaxed);
    if (cur == key) return true;
    if (cur == 0) {
      if (slots_[at].compare_exchange_strong(cur, key, std::memory_order_relaxed)) return true;
      if (cur == key) return true;  // another ray reported the same brick first
    }
  }
  failed_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

std::vector<std::uint64_t> MissingBrickSet::drain() {
  std::vector<std::uint64_t> keys;
  for (std::size_t i = 0; i < capacity_; ++i) {
    const std::uint64_t k = slots_[i].exchange(0, std::memory_order_relaxed);
    if (k != 0) keys.push_back(k);
  }
  std::sort(keys.begin(), keys.end());
  failed_.store(0, std::memory_order_relaxed);
  return keys;
}

BrickPool::BrickPool(const BrickSource& source, std::uint32_t component, std::uint64_t budget_bytes, CachePolicy policy)
    : source_(source), component_(component), budget_(budget_bytes), policy_(policy) {
  std::uint64_t total = 0;
  for (std::size_t k = 0; k < source.level_count(); ++k) {
    level_base_.push_back(total);
    total += product(source.level(k).brick_grid);
  }
  slots_ = std::vector<Slot>(total);
}

BrickPool::~BrickPool() = default;

Vec3u BrickPool::brick_pos(std::size_t k, std::uint64_t index) const {
  const Vec3u& g = source_.level(k).brick_grid;
  return {index % g[0], (index / g[0]) % g[1], index / (g[0] * g[1])};
}

Status BrickPool::pin_coarsest() try {
  const std::size_t k = source_.level_count() - 1;
  std::vector<std::uint64_t> keys;
  for (std::uint64_t i = 0; i < product(source_.level(k).brick_grid); ++i) keys.push_back(pack_brick_key(k, i));
  BRICKFMT_ASSIGN_OR_RETURN(PageReport r, page_in(keys));
  if (r.deferred != 0)
    return out_of_memory("the brick pool (" + std::to_string(budget_) +
                         " bytes) cannot hold the coarsest level; give it more memory");
  for (std::uint64_t i = 0; i < product(source_.level(k).brick_grid); ++i) slots_[level_base_[k] + i].pinned = 1;
  return Status::ok();
} catch (...) {
  return detail::status_from_exception("BrickPool::pin_coarsest");
}

Result<PageReport> BrickPool::page_in(std::span<const std::uint64_t> keys) try {
  PageReport report;
  // What to load: valid, distinct, not resident, in the order given.
  struct Want {
    std::size_t level;
    std::uint64_t index, slot, floats;
  };
  std::vector<Want> want;
  std::vector<std::uint64_t> seen(keys.begin(), keys.end());
  std::sort(seen.begin(), seen.end());
  seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
  std::vector<bool> taken(seen.size(), false);
  for (std::uint64_t key : keys) {  // in the caller's order of priority, each key once
    if (key == 0) continue;
    const std::size_t at = static_cast<std::size_t>(std::lower_bound(seen.begin(), seen.end(), key) - seen.begin());
    if (taken[at]) continue;
    taken[at] = true;
    const std::size_t k = brick_key_level(key);
    const std::uint64_t i = brick_key_index(key);
    if (k >= source_.level_count() || i >= product(source_.level(k).brick_grid)) continue;
    ++report.requested;
    const std::uint64_t slot = level_base_[k] + i;
    if (slots_[slot].data.load(std::memory_order_relaxed)) {
      ++report.already_resident;
      continue;
    }
    want.push_back({k, i, slot, product(source_.brick_dims(k, brick_pos(k, i)))});
  }

  // Eviction order, victim first, fixed for this call (lookups do not run now).
  std::vector<std::uint64_t> victims;
  victims.reserve(resident_.size());
  for (const auto& [slot, r] : resident_)
    if (!slots_[slot].pinned) victims.push_back(slot);
  auto lru_less = [&](std::uint64_t a, std::uint64_t b) {
    const auto ua = slots_[a].last_used.load(std::memory_order_relaxed);
    const auto ub = slots_[b].last_used.load(std::memory_order_relaxed);
    return ua != ub ? ua < ub : resident_.at(a).loaded_seq < resident_.at(b).loaded_seq;
  };
  if (policy_ == CachePolicy::kLru) {
    std::sort(victims.begin(), victims.end(), lru_less);
  } else {
    const auto now = frame_;
    auto old_end = std::partition(victims.begin(), victims.end(), [&](std::uint64_t s) {
      return slots_[s].last_used.load(std::memory_order_relaxed) != now;
    });
    std::sort(victims.begin(), old_end, lru_less);
    // Used in this frame: most recently loaded first.
    std::sort(old_end, victims.end(), [&](std::uint64_t a, std::uint64_t b) {
      return resident_.at(a).loaded_seq > resident_.at(b).loaded_seq;
    });
  }

  std::size_t next_victim = 0;
  std::uint64_t planned = resident_bytes_;
  std::vector<Want> load;
  std::vector<std::uint64_t> evict;
  for (const Want& w : want) {
    const std::uint64_t bytes = w.floats * sizeof(float);
    // Evictions made for a brick that still does not fit are taken back; a
    // smaller brick later in the list may still fit.
    const std::size_t victim_mark = next_victim, evict_mark = evict.size();
    const std::uint64_t planned_mark = planned;
    while (planned + bytes > budget_ && next_victim < victims.size()) {
      const std::uint64_t v = victims[next_victim++];
      planned -= resident_.at(v).floats * sizeof(float);
      evict.push_back(v);
    }
    if (planned + bytes > budget_) {
      next_victim = victim_mark;
      evict.resize(evict_mark);
      planned = planned_mark;
      ++report.deferred;
      continue;
    }
    planned += bytes;
    load.push_back(w);
  }

  for (std::uint64_t v : evict) {
    slots_[v].data.store(nullptr, std::memory_order_relaxed);
    resident_bytes_ -= resident_.at(v).floats * sizeof(float);
    --resident_count_;
    resident_.erase(v);
  }
  report.evicted = evict.size();

  const SourceCounters before = source_.counters();
  std::vector<std::unique_ptr<float[]>> loaded(load.size());
  std::vector<Status> errors(load.size());
  tbb::parallel_for(std::size_t{0}, load.size(), [&](std::size_t j) {
    const Want& w = load[j];
    loaded[j] = std::make_unique_for_overwrite<float[]>(w.floats);
    errors[j] = source_.read_brick(w.level, brick_pos(w.level, w.index), component_,
                                   std::span<float>(loaded[j].get(), w.floats));
    detail::tsan_release(&errors[j]);  // everything this task wrote: the join, for TSan (core/tsan_handoff.hpp)
  });
  for (const Status& e : errors) detail::tsan_acquire(&e);
  for (std::size_t j = 0; j < load.size(); ++j) {
    if (!errors[j].is_ok()) return errors[j];
    const Want& w = load[j];
    slots_[w.slot].data.store(loaded[j].get(), std::memory_order_release);
    resident_bytes_ += w.floats * sizeof(float);
    ++resident_count_;
    report.pool_bytes_paged += w.floats * sizeof(float);
    resident_.emplace(w.slot, Resident{std::move(loaded[j]), w.floats, ++seq_});
  }
  report.paged = load.size();
  const SourceCounters after = source_.counters();
  report.bytes_read = after.bytes_read - before.bytes_read;
  report.bytes_decoded = after.bytes_decoded - before.bytes_decoded;
  return report;
} catch (...) {
  return detail::status_from_exception("BrickPool::page_in");
}

std::uint64_t BrickPool::touched_bricks(std::uint32_t since) const {
  since = std::max<std::uint32_t>(since, 1);
  std::uint64_t n = 0;
  for (const Slot& s : slots_) n += s.last_used.load(std::memory_order_relaxed) >= since;
  return n;
}

std::uint64_t BrickPool::touched_bytes(std::uint32_t since) const {
  since = std::max<std::uint32_t>(since, 1);
  std::uint64_t bytes = 0;
  for (std::size_t k = 0; k < source_.level_count(); ++k) {
    const std::uint64_t n = product(source_.level(k).brick_grid);
    for (std::uint64_t i = 0; i < n; ++i)
      if (slots_[level_base_[k] + i].last_used.load(std::memory_order_relaxed) >= since)
        bytes += product(source_.brick_dims(k, brick_pos(k, i))) * sizeof(float);
  }
  return bytes;
}

std::uint64_t BrickPool::total_bytes() const {
  std::uint64_t bytes = 0;
  for (std::size_t k = 0; k < source_.level_count(); ++k) {
    const std::uint64_t n = product(source_.level(k).brick_grid);
    for (std::uint64_t i = 0; i < n; ++i) bytes += product(source_.brick_dims(k, brick_pos(k, i))) * sizeof(float);
  }
  return bytes;
}

}  // namespace brickfmt
