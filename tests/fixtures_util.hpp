// Helpers for tests that write their own input files: a temporary directory
// that removes itself, byte builders (endian-aware), zlib/gzip compression,
// reading a whole SlabSource in slabs, and finding external tools on PATH.
//
//   TempDir dir;
//   write_file(dir.file("a.raw"), to_bytes(values, /*big_endian=*/true));
//   auto all = read_volume(*input, /*slab_slices=*/1);
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "brickfmt/slab_source.hpp"

namespace brickfmt_test {

class TempDir {
 public:
  TempDir() {
    static std::atomic<unsigned> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            ("brickfmt_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "_" +
             std::to_string(std::random_device{}()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

inline void write_file(const std::string& path, std::span<const std::byte> data) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
  ASSERT_TRUE(f.good()) << "cannot write " << path;
}

inline void write_text(const std::string& path, const std::string& text) {
  write_file(path, std::as_bytes(std::span<const char>(text.data(), text.size())));
}

inline std::vector<std::byte> text_bytes(const std::string& s) {
  const auto b = std::as_bytes(std::span<const char>(s.data(), s.size()));
  return {b.begin(), b.end()};
}

inline std::string as_text(const std::vector<std::byte>& b) {
  return std::string(reinterpret_cast<const char*>(b.data()), b.size());
}

inline std::vector<std::byte> concat(std::initializer_list<std::span<const std::byte>> parts) {
  std::vector<std::byte> out;
  for (auto p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// Values as stored in a file of the given byte order.
template <class T>
std::vector<std::byte> to_bytes(const std::vector<T>& values, bool big_endian) {
  std::vector<std::byte> out(values.size() * sizeof(T));
  std::memcpy(out.data(), values.data(), out.size());
  if (big_endian != (std::endian::native == std::endian::big)) {
    for (std::size_t i = 0; i < out.size(); i += sizeof(T)) std::reverse(&out[i], &out[i] + sizeof(T));
  }
  return out;
}

// Native-order bytes, as read_slab returns them.
template <class T>
std::vector<std::byte> native_bytes(const std::vector<T>& values) {
  return to_bytes(values, std::endian::native == std::endian::big);
}

// Distinct values exercising sign, high bytes and fractions.
template <class T>
std::vector<T> test_values(std::size_t n, unsigned seed = 1) {
  std::vector<T> v(n);
  std::mt19937_64 rng(seed);
  for (std::size_t i = 0; i < n; ++i) {
    if constexpr (std::is_floating_point_v<T>) {
      v[i] = static_cast<T>((static_cast<double>(rng() % 2000001) - 1000000.0) / 7.0);
    } else {
      v[i] = static_cast<T>(rng());
    }
  }
  return v;
}

// zlib (windowBits 15) or gzip (31) compression of `data`.
inline std::vector<std::byte> deflate_bytes(std::span<const std::byte> data, bool gzip) {
  z_stream zs{};
  EXPECT_EQ(deflateInit2(&zs, 6, Z_DEFLATED, gzip ? 31 : 15, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::vector<std::byte> out(deflateBound(&zs, static_cast<uLong>(data.size())) + 64);
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(data.data()));
  zs.avail_in = static_cast<uInt>(data.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}
inline std::vector<std::byte> gzip_bytes(std::span<const std::byte> d) { return deflate_bytes(d, true); }
inline std::vector<std::byte> zlib_bytes(std::span<const std::byte> d) { return deflate_bytes(d, false); }

// The whole volume, read in slabs of `slab_slices` slices (the last may be shorter).
inline brickfmt::Result<std::vector<std::byte>> read_volume(brickfmt::SlabSource& src, std::uint64_t slab_slices) {
  const auto& d = src.describe();
  const std::uint64_t slice = d.dims[0] * d.dims[1] * d.voxel_bytes();
  std::vector<std::byte> all(slice * d.dims[2]);
  for (std::uint64_t z = 0; z < d.dims[2]; z += slab_slices) {
    const std::uint64_t nz = std::min(slab_slices, d.dims[2] - z);
    brickfmt::Status s = src.read_slab(z, nz, std::span(all).subspan(z * slice, nz * slice));
    if (!s) return s;
  }
  return all;
}

// Reading by single slices, by two slices and all at once gives `expected`.
// `reopen` makes a fresh source each time so streams start from the beginning.
template <class Reopen>
void expect_volume(Reopen reopen, const std::vector<std::byte>& expected) {
  for (std::uint64_t slab : {std::uint64_t{1}, std::uint64_t{2}, std::uint64_t{1} << 40}) {
    auto src = reopen();
    ASSERT_TRUE(src.is_ok()) << src.status().message();
    auto got = read_volume(**src, slab);
    ASSERT_TRUE(got.is_ok()) << "slabs of " << slab << ": " << got.status().message();
    ASSERT_EQ(got->size(), expected.size());
    EXPECT_TRUE(*got == expected) << "slabs of " << slab << " differ from the data written";
  }
}

// The first of `names` found as an executable on PATH (or given as an absolute path).
inline std::optional<std::string> find_tool(std::initializer_list<const char*> names) {
  const char* env = std::getenv("PATH");
  for (const char* name : names) {
    if (name[0] == '/') {
      if (::access(name, X_OK) == 0) return std::string(name);
      continue;
    }
    std::string path = env ? env : "";
    for (std::size_t b = 0; b <= path.size();) {
      std::size_t e = path.find(':', b);
      if (e == std::string::npos) e = path.size();
      const std::string candidate = path.substr(b, e - b) + "/" + name;
      if (e > b && ::access(candidate.c_str(), X_OK) == 0) return candidate;
      b = e + 1;
    }
  }
  return std::nullopt;
}

// A metadata value, or "<missing>" so comparisons fail readably.
inline std::string meta(const brickfmt::VolumeDesc& d, std::string_view key) {
  const std::string* v = brickfmt::find_metadata(d.metadata, key);
  return v ? *v : std::string("<missing ") + std::string(key) + ">";
}

inline int run_command(const std::string& cmd) { return std::system((cmd + " >/dev/null 2>&1").c_str()); }

inline std::vector<std::byte> read_file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::vector<char> c((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::vector<std::byte> out(c.size());
  std::memcpy(out.data(), c.data(), c.size());
  return out;
}

}  // namespace brickfmt_test
