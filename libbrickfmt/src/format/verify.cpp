#include "brickfmt/verify.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <new>
#include <thread>

namespace brickfmt {

VerifyReport verify_bricks(const Reader& r, unsigned threads, const VerifyProgressCallback& progress) {
  struct Item {
    std::size_t level;
    Vec3u pos;
  };
  std::vector<Item> items;
  for (std::size_t k = 0; k < r.level_count(); ++k) {
    const Vec3u g = r.level(k).brick_grid;
    for (std::uint64_t z = 0; z < g[2]; ++z)
      for (std::uint64_t y = 0; y < g[1]; ++y)
        for (std::uint64_t x = 0; x < g[0]; ++x) items.push_back({k, {x, y, z}});
  }
  VerifyReport report;
  report.bricks = items.size();
  std::mutex mutex;
  std::atomic<std::size_t> next{0}, done{0};
  std::atomic<std::uint64_t> bytes{0};
  auto work = [&] {
    std::vector<std::byte> buf;
    for (std::size_t i; (i = next.fetch_add(1)) < items.size();) {
      const Item& it = items[i];
      Status s;
      try {  // a brick too large to allocate is a problem of that brick, not the end of the run
        buf.resize(r.brick_bytes(it.level, it.pos, true));
        s = r.read_brick(it.level, it.pos, buf, true);
      } catch (const std::bad_alloc&) {
        s = out_of_memory("level " + std::to_string(it.level) + " brick: no memory for its decoded bytes");
      }
      bytes += r.brick(it.level, it.pos).stored_bytes;
      ++done;
      if (!s) {
        std::lock_guard<std::mutex> lock(mutex);
        report.problems.push_back(s.message());
        report.unreadable = report.unreadable || s.code() == ErrorCode::kIo;
      }
    }
  };
  std::vector<std::thread> pool;
  const unsigned n = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
  for (unsigned t = 0; t < n; ++t) pool.emplace_back(work);
  while (progress && done.load() < items.size()) {
    progress(done.load(), items.size(), bytes.load());
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (auto& t : pool) t.join();
  if (progress) progress(items.size(), items.size(), bytes.load());
  report.checked_bytes = bytes.load();
  std::sort(report.problems.begin(), report.problems.end());
  return report;
}

}  // namespace brickfmt
