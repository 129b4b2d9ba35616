// Test helpers: a SlabSource over a vector, temporary paths, and the
// independent reference computations the builder is checked against.
#pragma once

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "brickfmt/format.hpp"
#include "brickfmt/slab_source.hpp"
#include "exact_mean_reference.hpp"

namespace brickfmt::testing {

__extension__ typedef __int128 TestInt128;

class MemorySource final : public SlabSource {
 public:
  MemorySource(VolumeDesc desc, std::vector<std::byte> data) : desc_(std::move(desc)), data_(std::move(data)) {}
  const VolumeDesc& describe() const override { return desc_; }
  Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override {
    const std::size_t plane = desc_.dims[0] * desc_.dims[1] * desc_.voxel_bytes();
    if (out.size() != plane * nz || (z0 + nz) * plane > data_.size()) return internal_error("bad slab request");
    std::memcpy(out.data(), data_.data() + z0 * plane, out.size());
    ++calls;
    return Status::ok();
  }
  int calls = 0;

 private:
  VolumeDesc desc_;
  std::vector<std::byte> data_;
};

template <class T>
std::vector<std::byte> to_bytes(const std::vector<T>& v) {
  std::vector<std::byte> b(v.size() * sizeof(T));
  std::memcpy(b.data(), v.data(), b.size());
  return b;
}

template <class T>
std::vector<T> from_bytes(const std::vector<std::byte>& b) {
  std::vector<T> v(b.size() / sizeof(T));
  std::memcpy(v.data(), b.data(), v.size() * sizeof(T));
  return v;
}

// A unique path in the temp directory, removed with its directory at scope end.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / ("brickfmt-test-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Reference exact mean over the whole level-0 footprint of every voxel of a
// level with the given factors, written directly from the definition (one sum
// over the footprint, no cascade): integers in __int128 rounded half-to-even,
// floats exactly (GMP) and rounded once (MPFR), exact_mean_reference.hpp.
template <class T>
struct FloatReferenceOf {
  using type = char;  // integers: unused
};
template <>
struct FloatReferenceOf<float> {
  using type = ReferenceMean<float>;
};
template <>
struct FloatReferenceOf<double> {
  using type = ReferenceMean<double>;
};
template <class T>
using FloatReference = typename FloatReferenceOf<T>::type;

template <class T>
std::vector<T> reference_mean_level(const std::vector<T>& l0, const Vec3u& n0, std::uint32_t comps,
                                    const Vec3u& factors, const Vec3u& dims) {
  std::vector<T> out(product(dims) * comps);
  for (std::uint64_t z = 0; z < dims[2]; ++z)
    for (std::uint64_t y = 0; y < dims[1]; ++y)
      for (std::uint64_t x = 0; x < dims[0]; ++x)
        for (std::uint32_t c = 0; c < comps; ++c) {
          TestInt128 isum = 0;
          FloatReference<T> fsum;
          std::uint64_t count = 0;
          for (std::uint64_t zz = z * factors[2]; zz < std::min((z + 1) * factors[2], n0[2]); ++zz)
            for (std::uint64_t yy = y * factors[1]; yy < std::min((y + 1) * factors[1], n0[1]); ++yy)
              for (std::uint64_t xx = x * factors[0]; xx < std::min((x + 1) * factors[0], n0[0]); ++xx) {
                const T v = l0[((zz * n0[1] + yy) * n0[0] + xx) * comps + c];
                if constexpr (std::is_floating_point_v<T>) {
                  fsum.add(v);
                } else {
                  isum += static_cast<TestInt128>(v);
                }
                ++count;
              }
          T r;
          if constexpr (std::is_floating_point_v<T>) {
            r = fsum.mean();
          } else {
            const TestInt128 n = count;
            TestInt128 q = isum / n, rem = isum % n;
            if (rem < 0) {
              q -= 1;
              rem += n;
            }
            if (2 * rem > n || (2 * rem == n && (q % 2 != 0))) q += 1;
            r = static_cast<T>(q);
          }
          out[((z * dims[1] + y) * dims[0] + x) * comps + c] = r;
        }
  return out;
}

}  // namespace brickfmt::testing
