// Brick decode throughput of the Reader (decoded voxel bytes per second, all
// bricks of a level-0 CT-like 256^3 uint16 volume), per codec, against a memcpy
// of the same bytes. Files are built once per codec in the temp directory.
#include <benchmark/benchmark.h>

#include <cstring>
#include <filesystem>
#include <map>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "volume_input.hpp"

namespace {

const std::string& bench_file(const std::string& codec) {
  static std::map<std::string, std::string> files;
  auto it = files.find(codec);
  if (it != files.end()) return it->second;
  const std::string path =
      (std::filesystem::temp_directory_path() / ("brickfmt-decode-bench-" + codec + ".brick")).string();
  auto src = brickconv::open_volume("synth:ct:256x256x256:u16", "", {});
  brickfmt::BuildOptions opt;
  opt.chain.codec = *brickfmt::parse_codec_spec(codec);
  if (!src || !brickfmt::build_file(**src, opt, path)) std::abort();
  return files[codec] = path;
}

void BM_DecodeLevel0(benchmark::State& state, const std::string& codec) {
  auto reader = brickfmt::Reader::open(bench_file(codec));
  if (!reader) {
    state.SkipWithError(reader.status().message().c_str());
    return;
  }
  const auto& lv = reader->level(0);
  std::vector<std::byte> buf;
  std::uint64_t bytes = 0;
  for (auto _ : state) {
    for (std::uint64_t z = 0; z < lv.brick_grid[2]; ++z)
      for (std::uint64_t y = 0; y < lv.brick_grid[1]; ++y)
        for (std::uint64_t x = 0; x < lv.brick_grid[0]; ++x) {
          buf.resize(reader->brick_bytes(0, {x, y, z}, true));
          if (!reader->read_brick(0, {x, y, z}, buf, true).is_ok()) state.SkipWithError("decode failed");
          bytes += buf.size();
        }
    benchmark::DoNotOptimize(buf.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}

void BM_MemcpyLevel0(benchmark::State& state) {
  const std::size_t n = std::size_t{66} * 66 * 66 * 2;  // one brick with ghosts
  std::vector<std::byte> a(n, std::byte{1}), b(n);
  for (auto _ : state) {
    for (int i = 0; i < 64; ++i) {
      std::memcpy(b.data(), a.data(), n);
      benchmark::ClobberMemory();
    }
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * 64 * static_cast<std::int64_t>(n));
}

BENCHMARK_CAPTURE(BM_DecodeLevel0, none, std::string("none"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DecodeLevel0, lz4, std::string("lz4"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DecodeLevel0, zstd1, std::string("zstd:1"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DecodeLevel0, zstd9, std::string("zstd:9"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DecodeLevel0, bzip2, std::string("bzip2:9"))->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MemcpyLevel0)->Unit(benchmark::kMillisecond);

}  // namespace
