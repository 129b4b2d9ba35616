// The VolumeInput of the formats read through a library call per block of
// whole slices (HDF5's H5Dread, NetCDF-C's nc_get_vara): it checks each
// request, serves it from blocks aligned to the file's chunking
// (slab_blocks.hpp) and turns running out of memory into an error value. A
// format supplies read_block and nothing else of read_slab.
//
//   class Hdf5Input final : public BlockedInput {
//     Status read_block(std::uint64_t bz, std::uint64_t bn, std::span<std::byte> dst) override;
//   };
//   const std::uint64_t block = plan_block_slices(desc, chunk_z, where, warnings);
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "described_input.hpp"
#include "slab_blocks.hpp"

namespace brickconv::detail {

// Slices per block for a volume stored in chunks `chunk_z` slices deep (1: not
// chunked), with a warning when a chunk is too deep to read whole.
std::uint64_t plan_block_slices(const brickfmt::VolumeDesc& desc, std::uint64_t chunk_z, const std::string& where,
                                std::vector<std::string>& warnings);

class BlockedInput : public DescribedInput {
 public:
  // `format` must outlive the input (a literal); `label` names the input in
  // messages ("HDF5 'cells.h5'").
  BlockedInput(std::string_view format, brickfmt::VolumeDesc desc, std::uint64_t block_slices,
               std::vector<std::string> warnings, std::string label);
  brickfmt::Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) final;

 protected:
  // Slices [bz, bz + bn) into dst (bn whole slices), bz a multiple of the block depth.
  virtual brickfmt::Status read_block(std::uint64_t bz, std::uint64_t bn, std::span<std::byte> dst) = 0;
  // "<label>: reading slices A..B: <why>", kCorrupt.
  brickfmt::Status block_error(std::uint64_t bz, std::uint64_t bn, const std::string& why) const;

 private:
  SlabBlocks blocks_;
  std::string label_;
};

}  // namespace brickconv::detail
