// Brick-order generation speed per layout, against a memory-bound floor (allocate + iota
// of the same count): shows that every curve is O(bricks) with a small constant, also on
// flat and 1x1xN grids. Reported as items (bricks) per second. BENCHMARK_MAIN lives in
// another file of the bench binary.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>
#include <numeric>
#include <vector>

#include "brickfmt/layout.hpp"

namespace {

std::array<std::uint64_t, 3> grid_of(const benchmark::State& state) {
  return {static_cast<std::uint64_t>(state.range(0)), static_cast<std::uint64_t>(state.range(1)),
          static_cast<std::uint64_t>(state.range(2))};
}

void set_bricks_processed(benchmark::State& state) {
  const auto g = grid_of(state);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(g[0] * g[1] * g[2]));
}

void BM_IotaBaseline(benchmark::State& state) {
  const auto g = grid_of(state);
  for (auto _ : state) {
    std::vector<std::uint64_t> order(g[0] * g[1] * g[2]);
    std::iota(order.begin(), order.end(), std::uint64_t{0});
    benchmark::DoNotOptimize(order.data());
  }
  set_bricks_processed(state);
}

template <brickfmt::Layout kLayout>
void BM_BrickOrder(benchmark::State& state) {
  const auto g = grid_of(state);
  for (auto _ : state) {
    std::vector<std::uint64_t> order = brickfmt::make_brick_order(kLayout, g, 1);
    benchmark::DoNotOptimize(order.data());
  }
  set_bricks_processed(state);
}

void curve_grids(benchmark::internal::Benchmark* bench) {
  bench->ArgNames({"gx", "gy", "gz"});
  bench->Args({16, 16, 16})->Args({64, 64, 64})->Args({256, 256, 4})->Args({1, 1, 100000});
  // Big and flat: 3M and 33M bricks, to catch anything worse than O(bricks).
  bench->Args({1000, 1000, 3})->Args({4096, 4096, 2})->Unit(benchmark::kMillisecond);
}

}  // namespace

BENCHMARK(BM_IotaBaseline)->Apply(curve_grids);
BENCHMARK(BM_BrickOrder<brickfmt::Layout::kScanline>)->Apply(curve_grids);
BENCHMARK(BM_BrickOrder<brickfmt::Layout::kMorton>)->Apply(curve_grids);
BENCHMARK(BM_BrickOrder<brickfmt::Layout::kHilbert>)->Apply(curve_grids);
BENCHMARK(BM_BrickOrder<brickfmt::Layout::kRandom>)->Apply(curve_grids);
