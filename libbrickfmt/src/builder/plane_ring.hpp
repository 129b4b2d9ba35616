// A level's sliding window of x-y planes: the last W planes that brick rows
// (inner size plus ghosts along z) still need. Plane z lives in slot z mod W.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace brickfmt::detail {

class PlaneRing {
 public:
  PlaneRing() = default;
  PlaneRing(std::uint64_t capacity, std::size_t plane_bytes) : plane_bytes_(plane_bytes) {
    for (std::uint64_t i = 0; i < capacity; ++i) planes_.emplace_back(new std::byte[plane_bytes]);
  }
  std::byte* plane(std::uint64_t z) { return planes_[z % planes_.size()].get(); }
  const std::byte* plane(std::uint64_t z) const { return planes_[z % planes_.size()].get(); }
  std::size_t plane_bytes() const { return plane_bytes_; }

 private:
  std::size_t plane_bytes_ = 0;
  std::vector<std::unique_ptr<std::byte[]>> planes_;
};

}  // namespace brickfmt::detail
