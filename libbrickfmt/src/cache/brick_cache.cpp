#include "brickfmt/brick_cache.hpp"
#include "core/api_errors.hpp"

#include <condition_variable>
#include <list>
#include <mutex>
#include <unordered_map>

namespace brickfmt {

struct BrickCache::Impl {
  struct Slot {
    std::shared_ptr<const DecodedBrick> brick;  // null while loading
    Status error;
    bool loading = true;
    std::uint64_t bytes = 0;
    std::uint64_t frame = 0;
    std::list<std::uint64_t>::iterator lru;  // position in `order` (front = most recent)
  };
  const Reader& reader;
  std::uint64_t budget;
  CachePolicy policy;
  mutable std::mutex mutex;
  std::condition_variable loaded;
  std::unordered_map<std::uint64_t, Slot> slots;
  std::list<std::uint64_t> order;
  std::uint64_t resident = 0;
  std::uint64_t frame = 0;
  CacheCounters counters;
  std::vector<std::uint64_t> level_first;

  Impl(const Reader& r, std::uint64_t b, CachePolicy p) : reader(r), budget(b), policy(p) {
    std::uint64_t first = 0;
    for (std::size_t k = 0; k < r.level_count(); ++k) {
      level_first.push_back(first);
      first += product(r.level(k).brick_grid);
    }
  }

  std::uint64_t key(std::size_t level, const Vec3u& p) const {
    const Vec3u& g = reader.level(level).brick_grid;
    return level_first[level] + (p[2] * g[1] + p[1]) * g[0] + p[0];
  }

  void touch(Slot& s, std::uint64_t k) {
    order.erase(s.lru);
    order.push_front(k);
    s.lru = order.begin();
    s.frame = frame;
  }

  // Evicts until `incoming` more bytes fit; never the brick `keep` or one still loading.
  void make_room(std::uint64_t incoming, std::uint64_t keep) {
    while (resident + incoming > budget && !order.empty()) {
      std::uint64_t victim = UINT64_MAX;
      const std::uint64_t oldest = order.back();
      if (policy == CachePolicy::kLru || slots.at(oldest).frame != frame) {
        for (auto it = order.rbegin(); it != order.rend(); ++it) {  // least recent first
          if (*it != keep && !slots.at(*it).loading) {
            victim = *it;
            break;
          }
        }
      } else {
        for (auto it = order.begin(); it != order.end(); ++it) {  // every brick is in this frame: MRU
          if (*it != keep && !slots.at(*it).loading) {
            victim = *it;
            break;
          }
        }
      }
      if (victim == UINT64_MAX) return;
      Slot& s = slots.at(victim);
      resident -= s.bytes;
      order.erase(s.lru);
      slots.erase(victim);
      ++counters.evictions;
    }
  }
};

BrickCache::BrickCache(const Reader& reader, std::uint64_t budget_bytes, CachePolicy policy)
    : impl_(std::make_unique<Impl>(reader, budget_bytes, policy)) {}
BrickCache::~BrickCache() = default;

const Reader& BrickCache::reader() const { return impl_->reader; }

Result<std::shared_ptr<const DecodedBrick>> BrickCache::get(std::size_t level, const Vec3u& pos) try {
  Impl& m = *impl_;
  if (level >= m.reader.level_count()) return invalid_argument("level " + std::to_string(level) + " does not exist");
  const Vec3u& g = m.reader.level(level).brick_grid;
  if (pos[0] >= g[0] || pos[1] >= g[1] || pos[2] >= g[2]) return invalid_argument("brick position outside the grid");
  const std::uint64_t k = m.key(level, pos);
  std::unique_lock<std::mutex> lock(m.mutex);
  auto it = m.slots.find(k);
  if (it != m.slots.end()) {
    m.touch(it->second, k);
    m.loaded.wait(lock, [&] {
      auto f = m.slots.find(k);
      return f == m.slots.end() || !f->second.loading;
    });
    auto f = m.slots.find(k);
    if (f != m.slots.end()) {
      ++m.counters.hits;
      if (!f->second.error.is_ok()) return f->second.error;
      return f->second.brick;
    }
    // Loaded, then evicted by another thread before this one woke up (a cache under
    // pressure): load it again, as a miss.
  }
  ++m.counters.misses;
  const std::uint64_t bytes = m.reader.brick_bytes(level, pos, true);
  m.make_room(bytes, UINT64_MAX);
  Impl::Slot& slot = m.slots[k];
  slot.bytes = bytes;
  m.order.push_front(k);
  slot.lru = m.order.begin();
  slot.frame = m.frame;
  m.resident += bytes;
  lock.unlock();

  std::shared_ptr<DecodedBrick> brick;
  Status s;
  try {  // whatever happens here, the slot must stop loading: other threads wait for it
    brick = std::make_shared<DecodedBrick>();
    brick->level = level;
    brick->pos = pos;
    brick->dims = m.reader.brick_dims(level, pos, true);
    brick->data.resize(bytes);
    s = m.reader.read_brick(level, pos, brick->data, true);
  } catch (...) {
    s = detail::status_from_exception("BrickCache::get");
  }

  lock.lock();
  m.counters.bytes_read += m.reader.brick(level, pos).stored_bytes;
  Impl::Slot& done = m.slots.at(k);
  done.loading = false;
  if (!s) {
    // Kept (holding no bytes) so that threads waiting for it get the same error.
    m.resident -= done.bytes;
    done.bytes = 0;
    done.error = s;
    lock.unlock();
    m.loaded.notify_all();
    return s;
  }
  m.counters.bytes_decoded += bytes;
  done.brick = brick;
  m.make_room(0, k);  // bricks larger than the budget do not stay beyond the next call
  lock.unlock();
  m.loaded.notify_all();
  return std::shared_ptr<const DecodedBrick>(brick);
} catch (...) {
  return detail::status_from_exception("BrickCache::get");
}

void BrickCache::end_frame() {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  ++impl_->frame;
}

CacheCounters BrickCache::counters() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->counters;
}

void BrickCache::reset_counters() {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->counters = {};
}

std::uint64_t BrickCache::resident_bytes() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->resident;
}

std::size_t BrickCache::resident_bricks() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->slots.size();
}

}  // namespace brickfmt
