// The rebricker against natively small-bricked files: small bricks served per
// second from large stored ones (cold and warm cache) and from a native file
// at the small size; and, for a 36-frame rotation sequence of brick requests
// (the front half of the volume, front to back, for each view direction),
// stored bytes read, bytes decoded and time. Data: 256^3 CT-like uint16.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "brickfmt/builder.hpp"
#include "brickfmt/rebrick.hpp"
#include "volume_input.hpp"

namespace {

using namespace brickfmt;

const std::string& file_for(std::uint64_t inner, std::uint32_t ghost) {
  static std::map<std::pair<std::uint64_t, std::uint32_t>, std::string> files;
  auto key = std::make_pair(inner, ghost);
  if (auto it = files.find(key); it != files.end()) return it->second;
  const std::string path =
      (std::filesystem::temp_directory_path() /
       ("brickfmt-rebrick-bench-" + std::to_string(inner) + "-" + std::to_string(ghost) + ".brick"))
          .string();
  auto src = brickconv::open_volume("synth:ct:256x256x256:u16", "", {});
  BuildOptions opt;
  opt.brick_inner = {inner, inner, inner};
  opt.ghost = ghost;
  opt.sub_brick_stats.emplace();  // exactly these tables
  for (std::uint64_t s : {16u, 32u, 64u}) {
    if (s < inner) opt.sub_brick_stats->push_back({{s, s, s}, 1});
  }
  if (!src || !build_file(**src, opt, path)) std::abort();
  return files[key] = path;
}

// Level-0 small bricks of the front half for view direction `angle`, front to back.
std::vector<Vec3u> rotation_frame(const Vec3u& grid, double angle) {
  const double dx = std::cos(angle), dz = std::sin(angle);
  std::vector<std::pair<double, Vec3u>> v;
  for (std::uint64_t z = 0; z < grid[2]; ++z)
    for (std::uint64_t y = 0; y < grid[1]; ++y)
      for (std::uint64_t x = 0; x < grid[0]; ++x) {
        const double cx = (x + 0.5) / grid[0] - 0.5, cz = (z + 0.5) / grid[2] - 0.5;
        const double depth = -(cx * dx + cz * dz);
        if (depth < 0) v.push_back({depth, {x, y, z}});
      }
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Vec3u> out;
  for (auto& p : v) out.push_back(p.second);
  return out;
}

void BM_ServeRebricked(benchmark::State& state) {
  const std::uint64_t stored = state.range(0), served = state.range(1);
  const bool warm = state.range(2) != 0;
  auto reader = Reader::open(file_for(stored, 1));
  if (!reader) return state.SkipWithError("open failed");
  std::uint64_t bricks = 0;
  std::vector<std::byte> buf;
  std::unique_ptr<BrickCache> cache = std::make_unique<BrickCache>(*reader, 1ull << 30, CachePolicy::kFrameAware);
  auto view = RebrickedView::create(*cache, {served, served, served}, 1);
  if (!view) return state.SkipWithError(view.status().message().c_str());
  const Vec3u g = view->level(0).brick_grid;
  for (auto _ : state) {
    if (!warm) {
      state.PauseTiming();
      cache = std::make_unique<BrickCache>(*reader, 1ull << 30, CachePolicy::kFrameAware);
      view = RebrickedView::create(*cache, {served, served, served}, 1);
      state.ResumeTiming();
    }
    for (std::uint64_t i = 0; i < product(g); ++i) {
      const Vec3u p{i % g[0], (i / g[0]) % g[1], i / g[0] / g[1]};
      buf.resize(view->brick_bytes(0, p, true));
      if (!view->read_brick(0, p, buf, true).is_ok()) state.SkipWithError("read failed");
      ++bricks;
    }
  }
  state.counters["bricks_per_s"] = benchmark::Counter(static_cast<double>(bricks), benchmark::Counter::kIsRate);
}

void BM_ServeNative(benchmark::State& state) {
  const std::uint64_t served = state.range(0);
  auto reader = Reader::open(file_for(served, 1));
  if (!reader) return state.SkipWithError("open failed");
  const Vec3u g = reader->level(0).brick_grid;
  std::vector<std::byte> buf;
  std::uint64_t bricks = 0;
  for (auto _ : state) {
    for (std::uint64_t i = 0; i < product(g); ++i) {
      const Vec3u p{i % g[0], (i / g[0]) % g[1], i / g[0] / g[1]};
      buf.resize(reader->brick_bytes(0, p, true));
      if (!reader->read_brick(0, p, buf, true).is_ok()) state.SkipWithError("read failed");
      ++bricks;
    }
  }
  state.counters["bricks_per_s"] = benchmark::Counter(static_cast<double>(bricks), benchmark::Counter::kIsRate);
}

// A rotation sequence through an 8 MiB frame-aware cache (a quarter of the volume): what the disk and the
// decoder do for served bricks of `served` from stored bricks of `stored`
// (stored == served: the native case).
void BM_RotationSequence(benchmark::State& state) {
  const std::uint64_t stored = state.range(0), served = state.range(1);
  if (served > stored) return state.SkipWithError("served larger than stored");
  auto reader = Reader::open(file_for(stored, 1));
  if (!reader) return state.SkipWithError("open failed");
  CacheCounters total;
  std::uint64_t served_bricks = 0;
  for (auto _ : state) {
    BrickCache cache(*reader, 8ull << 20, CachePolicy::kFrameAware);
    auto view = RebrickedView::create(cache, {served, served, served}, 1);
    std::vector<std::byte> buf;
    for (int f = 0; f < 36; ++f) {
      for (const Vec3u& p : rotation_frame(view->level(0).brick_grid, f * M_PI / 18)) {
        buf.resize(view->brick_bytes(0, p, true));
        if (!view->read_brick(0, p, buf, true).is_ok()) state.SkipWithError("read failed");
        ++served_bricks;
      }
      cache.end_frame();
    }
    total = cache.counters();
  }
  state.counters["MiB_read"] = static_cast<double>(total.bytes_read) / (1 << 20);
  state.counters["MiB_decoded"] = static_cast<double>(total.bytes_decoded) / (1 << 20);
  state.counters["stored_misses"] = static_cast<double>(total.misses);
  state.counters["bricks_per_s"] = benchmark::Counter(static_cast<double>(served_bricks), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_ServeRebricked)
    ->ArgsProduct({{64, 128, 256}, {16, 32, 64}, {0, 1}})
    ->ArgNames({"stored", "served", "warm"})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ServeNative)->ArgsProduct({{16, 32, 64}})->ArgNames({"served"})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RotationSequence)
    ->ArgsProduct({{16, 32, 64, 128, 256}, {16, 32, 64}})
    ->ArgNames({"stored", "served"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
