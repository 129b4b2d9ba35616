// Serves read_slab requests (the builder asks for one slice at a time) from
// blocks of whole slices that an importer reads in one call, aligned to the
// file's own storage: a chunked dataset decompresses each chunk once when the
// block is a whole number of chunks deep, and every library call is amortised
// over many slices.
//
//   SlabBlocks blocks(slice_bytes, depth, choose_block_slices(slice_bytes, depth, chunk_z));
//   return blocks.read(z0, nz, out, [&](std::uint64_t bz, std::uint64_t bn, std::span<std::byte> dst) {
//     return read_slices_from_file(bz, bn, dst);  // slices [bz, bz + bn), bz a multiple of the block depth
//   });
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "brickfmt/status.hpp"

namespace brickconv::detail {

// Blocks aim at this many bytes; a chunked file's block is at least one chunk deep
// unless that exceeds kMaxBlockBytes (then chunks are decompressed more than once).
inline constexpr std::uint64_t kTargetBlockBytes = std::uint64_t{16} << 20;
inline constexpr std::uint64_t kMaxBlockBytes = std::uint64_t{512} << 20;

// Slices per block: a multiple of `chunk_z` (1 = not chunked) near kTargetBlockBytes.
inline std::uint64_t choose_block_slices(std::uint64_t slice_bytes, std::uint64_t depth, std::uint64_t chunk_z) {
  slice_bytes = std::max<std::uint64_t>(slice_bytes, 1);
  chunk_z = std::clamp<std::uint64_t>(chunk_z, 1, std::max<std::uint64_t>(depth, 1));
  std::uint64_t n;
  if (chunk_z * slice_bytes > kMaxBlockBytes) {
    n = std::max<std::uint64_t>(1, kMaxBlockBytes / slice_bytes);
  } else {
    n = chunk_z * std::max<std::uint64_t>(1, kTargetBlockBytes / (chunk_z * slice_bytes));
  }
  return std::clamp<std::uint64_t>(n, 1, std::max<std::uint64_t>(depth, 1));
}

class SlabBlocks {
 public:
  SlabBlocks(std::uint64_t slice_bytes, std::uint64_t depth, std::uint64_t block_slices)
      : slice_(slice_bytes), depth_(depth), block_(std::max<std::uint64_t>(block_slices, 1)) {}

  std::uint64_t block_slices() const { return block_; }

  // Copies slices [z0, z0 + nz) into `out` (the caller has checked the request).
  // `fill(bz, bn, dst)` reads slices [bz, bz + bn) into dst (bn * slice bytes).
  template <class Fill>
  brickfmt::Status read(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out, Fill&& fill) {
    std::uint64_t z = z0;
    const std::uint64_t end = z0 + nz;
    while (z < end) {
      if (z >= have_z_ && z < have_z_ + have_n_) {
        const std::uint64_t n = std::min(end, have_z_ + have_n_) - z;
        std::memcpy(out.data() + (z - z0) * slice_, buffer_.data() + (z - have_z_) * slice_, n * slice_);
        z += n;
        continue;
      }
      const std::uint64_t bz = z / block_ * block_;
      const std::uint64_t bn = std::min(block_, depth_ - bz);
      if (bz == z && z + bn <= end) {  // a whole block inside the request: straight into out
        BRICKFMT_RETURN_IF_ERROR(fill(bz, bn, out.subspan((z - z0) * slice_, bn * slice_)));
        z += bn;
        continue;
      }
      have_n_ = 0;
      buffer_.resize(bn * slice_);
      BRICKFMT_RETURN_IF_ERROR(fill(bz, bn, std::span<std::byte>(buffer_)));
      have_z_ = bz;
      have_n_ = bn;
    }
    return brickfmt::Status::ok();
  }

 private:
  std::uint64_t slice_, depth_, block_;
  std::vector<std::byte> buffer_;
  std::uint64_t have_z_ = 0, have_n_ = 0;
};

}  // namespace brickconv::detail
