// The C API from C++: a uint16 field of two components per step on odd, prime-sized dims,
// put as byte runs of varying length that cut through voxels and slices (some copied, some
// borrowed), and also written as a raw dump with std::ofstream, so that insitu_test.sh can
// compare each step's file with brick-convert of its dump (and capture the ofstream writes).
//   stream_api_cpp DIR NX NY NZ STEPS OPTIONS
// Writes DIR/cpp_%04d.brick (+ DIR/cpp.series.json) and DIR/cppraw_%04d.raw. Exit 0, or 1.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "brickfmt/stream.h"

namespace {
void check(int rc, const char* what) {
  if (rc != BRICKFMT_OK) {
    std::fprintf(stderr, "stream_api_cpp: %s: status %d: %s\n", what, rc, brickfmt_stream_last_error());
    std::exit(1);
  }
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 7) {
    std::fprintf(stderr, "usage: stream_api_cpp DIR NX NY NZ STEPS OPTIONS\n");
    return 2;
  }
  const std::string dir = argv[1];
  const std::uint64_t nx = std::stoull(argv[2]), ny = std::stoull(argv[3]), nz = std::stoull(argv[4]);
  const int steps = std::stoi(argv[5]);
  brickfmt_stream_options* opt = brickfmt_stream_options_new();
  check(brickfmt_stream_options_parse(opt, argv[6]), "options");
  const brickfmt_volume vol{{nx, ny, nz}, BRICKFMT_U16, 2, {1, 1, 1}, {0, 0, 0}};
  check(brickfmt_stream_check((dir + "/cpp_%04d.brick").c_str(), &vol, opt), "check");
  brickfmt_stream* s = nullptr;
  check(brickfmt_stream_open((dir + "/cpp_%04d.brick").c_str(), &vol, opt, &s), "open");
  brickfmt_stream_options_free(opt);
  std::vector<std::uint16_t> v(nx * ny * nz * 2);
  for (int t = 0; t < steps; ++t) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::uint64_t x = i / 2 % nx, y = i / 2 / nx % ny, z = i / 2 / nx / ny;
      v[i] = static_cast<std::uint16_t>(i % 2 ? (x * y + z * 7 + t) % 997 : (x + y + z) / 3 + 1000 * t);
    }
    v[0] = 65535;  // the type's extremes: exact in every level's min/max
    v[1] = 0;
    char name[64];
    std::snprintf(name, sizeof name, "/cppraw_%04d.raw", t);
    std::ofstream raw(dir + name, std::ios::binary);
    raw.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * 2));
    raw.close();
    if (!raw) return 1;
    const auto* bytes = reinterpret_cast<const unsigned char*>(v.data());
    const std::size_t total = v.size() * 2;
    std::size_t at = 0, k = 0;
    while (at < total) {
      const std::size_t n = std::min(total - at, (k * 7919 + 13) % 9973 + 1);
      check(brickfmt_stream_put_bytes(s, bytes + at, n, k % 3 == 0 ? BRICKFMT_STREAM_BORROW : BRICKFMT_STREAM_COPY),
            "put_bytes");
      at += n;
      ++k;
    }
    check(brickfmt_stream_end_step(s), "end_step");
  }
  check(brickfmt_stream_close(s), "close");
  return 0;
}
