// Helpers shared by the netCDF, HDF5 and image-stack importer tests: running
// the formats' own command-line tools and capturing what they print, pulling
// numbers out of that text, converting a source to a .brick file and reading
// its level 0 back, and the loop that feeds an importer truncated and garbled files.
//
//   auto text = capture("ncdump -v v " + path);
//   auto level0 = level0_via_brick(*input, dir.file("a.brick"));
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "fixtures_util.hpp"
#include "volume_input.hpp"

namespace brickfmt_test {

// The command's standard output, or nullopt when it exits non-zero.
inline std::optional<std::string> capture(const std::string& cmd) {
  FILE* p = ::popen((cmd + " 2>/dev/null").c_str(), "r");
  if (!p) return std::nullopt;
  std::string out;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int rc = ::pclose(p);
  if (rc != 0) return std::nullopt;
  return out;
}

// Every number in `text` (integers, decimals, exponents, nan, inf), in order.
inline std::vector<double> numbers_in(std::string_view text) {
  std::vector<double> v;
  std::string s(text);
  const char* p = s.c_str();
  while (*p) {
    char* end = nullptr;
    const bool starts = (*p >= '0' && *p <= '9') || ((*p == '-' || *p == '+' || *p == '.') && p[1] != '\0');
    if (starts) {
      const double d = std::strtod(p, &end);
      if (end != p) {
        v.push_back(d);
        p = end;
        continue;
      }
    }
    ++p;
  }
  return v;
}

template <class T>
std::vector<T> values_of(const std::vector<std::byte>& b) {
  std::vector<T> v(b.size() / sizeof(T));
  std::memcpy(v.data(), b.data(), v.size() * sizeof(T));
  return v;
}

// Reads a source slice by slice into one reused buffer, as the builder does,
// stopping early past `max_bytes` in all (a damaged header may claim a huge
// volume); a slice over 64 MiB is not read at all. Returns the first error.
inline brickfmt::Status drain(brickfmt::SlabSource& src, std::uint64_t max_bytes = std::uint64_t{256} << 20) {
  const auto& d = src.describe();
  const std::uint64_t slice = d.dims[0] * d.dims[1] * d.voxel_bytes();
  if (slice > (std::uint64_t{64} << 20)) return brickfmt::Status::ok();
  std::vector<std::byte> buf(slice);
  for (std::uint64_t z = 0, total = 0; z < d.dims[2] && total < max_bytes; ++z, total += slice) {
    brickfmt::Status s = src.read_slab(z, 1, buf);
    if (!s) return s;
  }
  return brickfmt::Status::ok();
}

// Builds `path` from the source with small bricks (several per axis, so brick
// seams are crossed) and returns level 0 read back through the library's Reader.
inline std::vector<std::byte> level0_via_brick(brickfmt::SlabSource& src, const std::string& path) {
  brickfmt::BuildOptions opt;
  opt.brick_inner = {4, 4, 4};
  opt.threads = 1;
  auto report = brickfmt::build_file(src, opt, path);
  EXPECT_TRUE(report.is_ok()) << report.status().message();
  if (!report) return {};
  auto r = brickfmt::Reader::open(path);
  EXPECT_TRUE(r.is_ok()) << r.status().message();
  if (!r) return {};
  const auto& d = src.describe();
  std::vector<std::byte> out(brickfmt::product(d.dims) * d.voxel_bytes());
  const brickfmt::Status s = r->read_box(0, brickfmt::Box{{0, 0, 0}, d.dims}, out);
  EXPECT_TRUE(s.is_ok()) << s.message();
  return out;
}

// Damaged copies of `good`: every truncation in `cuts`, then `flips` copies with
// a few random bytes changed (seeded, so a failure can be replayed), written to
// `path` and opened with `open`. A truncated copy must give an error -- at open
// or reading a slab -- or, where the cut took nothing the volume needs,
// exactly `expected`: never success with data missing. A garbled copy must
// give a value or an error (formats without checksums cannot tell a changed
// voxel from a stored one), never a crash.
inline void fuzz_file(const std::vector<std::byte>& good, const std::string& path, int flips,
                      const std::function<brickconv::OpenResult(const std::string&)>& open,
                      const std::vector<std::byte>& expected) {
  auto attempt = [&](bool truncated) {
    auto in = open(path);
    if (!in.is_ok()) {
      EXPECT_FALSE(in.status().message().empty());
      return;
    }
    const auto& d = (*in)->describe();
    if (truncated && brickfmt::product(d.dims) * d.voxel_bytes() != expected.size()) {
      ADD_FAILURE() << "a truncated file opened as a volume of another size";
      return;
    }
    if (!truncated) {  // a garbled header may claim any size: read at most a bounded amount
      const brickfmt::Status s = drain(**in);
      if (!s) {
        EXPECT_FALSE(s.message().empty());
      }
      return;
    }
    auto all = read_volume(**in, 1);
    if (!all.is_ok()) {
      EXPECT_FALSE(all.status().message().empty());
      return;
    }
    EXPECT_TRUE(*all == expected) << "a truncated file read without error, and its data differ";
  };
  std::vector<std::size_t> cuts{0, 1, 4, 8, 16, 64, 200, good.size() / 3, good.size() / 2, good.size() - 1};
  for (std::size_t c : cuts) {
    if (c >= good.size()) continue;
    write_file(path, std::span(good).first(c));
    SCOPED_TRACE("truncated to " + std::to_string(c) + " bytes");
    attempt(true);
  }
  // BRICKFMT_FUZZ_ITERATIONS=N runs N garbled copies instead (longer local runs).
  if (const char* env = std::getenv("BRICKFMT_FUZZ_ITERATIONS")) flips = std::atoi(env);
  std::mt19937 rng(1234);
  for (int i = 0; i < flips; ++i) {
    auto bad = good;
    // Headers and metadata sit near the start (and HDF5's at the end): aim there.
    const std::size_t span = std::min<std::size_t>(bad.size(), 4096);
    for (int k = 0; k < 1 + static_cast<int>(rng() % 4); ++k) {
      const std::size_t at = (i % 2 == 0) ? rng() % span : bad.size() - 1 - rng() % span;
      bad[at] = static_cast<std::byte>(rng());
    }
    write_file(path, bad);
    SCOPED_TRACE("garbled copy " + std::to_string(i));
    attempt(false);
  }
}

}  // namespace brickfmt_test
