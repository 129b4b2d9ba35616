// The one main() of the Google Benchmark binary (codec, curve, decode benches).
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
