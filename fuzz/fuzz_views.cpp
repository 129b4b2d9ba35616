// What sits on a Reader and trusts its index (checksums repaired, file_input.hpp):
// BrickCache with evictions, RebrickedView over each stored sub-brick table and one
// shape without a table (records, generated bricks, exact records), BrickFileSource
// slabs of level 0, and the renderer's BrickSource and BrickPool.
#include <tbb/task_arena.h>

#include <algorithm>

#include "brickfmt/brick_source.hpp"
#include "brickfmt/ray_guidance.hpp"
#include "brickfmt/rebrick.hpp"
#include "file_input.hpp"
#include "fuzz_support.hpp"

namespace {
using namespace brickfmt;
using brickfmt_fuzz::check_error;
using brickfmt_fuzz::kMaxDecodedBytes;

void serve_small_bricks(BrickCache& cache, const Vec3u& inner, std::uint32_t ghost) {
  auto view = RebrickedView::create(cache, inner, ghost);
  if (!view) return check_error(view.status(), "RebrickedView::create");
  std::size_t budget = 48;  // small bricks per shape, so that one input stays fast
  for (std::size_t k = 0; k < view->level_count() && budget > 0; ++k) {
    const Vec3u g = view->level(k).brick_grid;
    for (std::uint64_t z = 0; z < g[2] && budget > 0; ++z)
      for (std::uint64_t y = 0; y < g[1] && budget > 0; ++y)
        for (std::uint64_t x = 0; x < g[0] && budget > 0; ++x, --budget) {
          (void)view->record(k, {x, y, z});
          if (view->brick_bytes(k, {x, y, z}, true) > kMaxDecodedBytes / 16) continue;  // 48 × 256 KiB at most
          std::vector<std::byte> b(view->brick_bytes(k, {x, y, z}, false));
          check_error(view->read_brick(k, {x, y, z}, b, false), "RebrickedView::read_brick");
          auto exact = view->exact_record(k, {x, y, z});
          if (!exact) check_error(exact.status(), "RebrickedView::exact_record");
        }
  }
}

void read_slabs(BrickCache& cache) {
  BrickFileSource slabs(cache, 0);
  const VolumeDesc& d = slabs.describe();
  const std::uint64_t slice = d.dims[0] * d.dims[1] * d.voxel_bytes();
  if (slice > kMaxDecodedBytes) return;
  std::vector<std::byte> out(slice);
  for (std::uint64_t z = 0; z < std::min<std::uint64_t>(d.dims[2], 8); ++z) {
    const Status s = slabs.read_slab(z, 1, out);
    check_error(s, "BrickFileSource::read_slab");
    if (!s) return;
  }
}

void render_side(const Reader& r) {
  auto source = make_stored_source(r);
  BrickPool pool(*source, 0, 1u << 20, CachePolicy::kFrameAware);  // the pool checks its budget before loading
  check_error(pool.pin_coarsest(), "BrickPool::pin_coarsest");
  const std::uint64_t n = std::min<std::uint64_t>(4, r.bricks(0).size());
  std::vector<std::uint64_t> keys;
  for (std::uint64_t i = 0; i < n; ++i) keys.push_back(pack_brick_key(0, i));
  auto paged = pool.page_in(keys);
  if (!paged) check_error(paged.status(), "BrickPool::page_in");
  for (std::uint64_t i = 0; i < n; ++i) {
    (void)pool.lookup(0, i);
    (void)source->range(0, {i % r.level(0).brick_grid[0], 0, 0}, 0);
  }
}
}  // namespace

int fuzz_one(const std::uint8_t* data, std::size_t size);

// One thread: BrickPool::page_in's parallel_for runs in this thread, so that waiting for
// TBB's workers on a busy machine is not mistaken for a hang (concurrency is the
// ThreadSanitizer stress test's subject, tests/unit/concurrency_stress_test.cpp).
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static tbb::task_arena one_thread(1);
  return one_thread.execute([&] { return fuzz_one(data, size); });
}

int fuzz_one(const std::uint8_t* data, std::size_t size) {
  std::vector<std::byte> bytes(size);
  if (size) std::memcpy(bytes.data(), data, size);
  if (!brickfmt_fuzz::repair_all_checksums(bytes)) return 0;
  auto r = Reader::open(make_memory_file(bytes));
  if (!r) brickfmt_fuzz::fail("a repaired file that opened once does not open again");
  // Every view decodes whole stored bricks, again and again as the cache evicts: none may
  // exceed 1 MiB (brick (0,0,0) of level 0 is the largest stored box of the file).
  if (r->brick_bytes(0, {0, 0, 0}, true) > kMaxDecodedBytes / 4) return 0;
  // A budget of a few bricks: the cache evicts on almost every miss.
  BrickCache cache(*r, 3 * r->brick_bytes(0, {0, 0, 0}, true),
                   (size & 1) ? CachePolicy::kLru : CachePolicy::kFrameAware);
  for (const SubBrickStats& t : r->sub_brick_stats()) serve_small_bricks(cache, t.inner, t.ghost);
  const Vec3u& bi = r->description().brick_inner;
  serve_small_bricks(cache, {std::max<std::uint64_t>(1, bi[0] / 2), std::max<std::uint64_t>(1, bi[1] / 3), bi[2]}, 1);
  cache.end_frame();
  read_slabs(cache);
  render_side(*r);
  return 0;
}
