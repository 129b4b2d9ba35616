#include <atomic>
#include <cstdio>
#include <mutex>
#include <thread>

#include "cli_common.hpp"
#include "inspect_actions.hpp"

namespace brickinspect {

using namespace brickfmt;

VerifyResult verify_file(const Reader& r, unsigned threads, bool quiet) {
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
  VerifyResult result;
  result.bricks = items.size();
  std::mutex mutex;
  std::atomic<std::size_t> next{0};
  std::atomic<std::uint64_t> bytes{0};
  brickcli::ProgressLine progress(!quiet);
  auto work = [&] {
    std::vector<std::byte> buf;
    for (std::size_t i; (i = next.fetch_add(1)) < items.size();) {
      const Item& it = items[i];
      buf.resize(r.brick_bytes(it.level, it.pos, true));
      Status s = r.read_brick(it.level, it.pos, buf, true);
      bytes += r.brick(it.level, it.pos).stored_bytes;
      if (!s) {
        std::lock_guard<std::mutex> lock(mutex);
        result.problems.push_back(s.message());
        result.unreadable = result.unreadable || s.code() == ErrorCode::kIo;
      }
    }
  };
  std::vector<std::thread> pool;
  const unsigned n = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
  for (unsigned t = 0; t < n; ++t) pool.emplace_back(work);
  while (next.load() < items.size() && progress.enabled()) {
    progress.update(double(std::min(next.load(), items.size())) / double(items.size()), bytes.load(), "verifying");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (auto& t : pool) t.join();
  progress.finish();
  result.checked_bytes = bytes.load();
  std::sort(result.problems.begin(), result.problems.end());
  return result;
}

}  // namespace brickinspect
