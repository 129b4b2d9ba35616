#include "blocked_input.hpp"

#include <new>

#include "importer_common.hpp"

namespace brickconv::detail {

std::uint64_t plan_block_slices(const brickfmt::VolumeDesc& desc, std::uint64_t chunk_z, const std::string& where,
                                std::vector<std::string>& warnings) {
  const std::uint64_t slice_bytes = desc.dims[0] * desc.dims[1] * desc.voxel_bytes();
  const std::uint64_t block = choose_block_slices(slice_bytes, desc.dims[2], chunk_z);
  if (chunk_z > 1 && block % chunk_z != 0)
    warnings.push_back(where + "chunks " + std::to_string(chunk_z) +
                       " slices deep are too large to read whole; each is decompressed more than once");
  return block;
}

BlockedInput::BlockedInput(std::string_view format, brickfmt::VolumeDesc desc, std::uint64_t block_slices,
                           std::vector<std::string> warnings, std::string label)
    : DescribedInput(format, std::move(desc), std::move(warnings)),
      blocks_(this->desc().dims[0] * this->desc().dims[1] * this->desc().voxel_bytes(), this->desc().dims[2],
              block_slices),
      label_(std::move(label)) {}

brickfmt::Status BlockedInput::read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) {
  BRICKFMT_RETURN_IF_ERROR(check_slab_request(desc(), z0, nz, out.size()));
  try {
    return blocks_.read(z0, nz, out, [this](std::uint64_t bz, std::uint64_t bn, std::span<std::byte> dst) {
      return read_block(bz, bn, dst);
    });
  } catch (const std::bad_alloc&) {
    return brickfmt::out_of_memory(label_ + ": out of memory reading slices");
  }
}

brickfmt::Status BlockedInput::block_error(std::uint64_t bz, std::uint64_t bn, const std::string& why) const {
  return brickfmt::corrupt(label_ + ": reading slices " + std::to_string(bz) + ".." + std::to_string(bz + bn - 1) +
                           ": " + why);
}

}  // namespace brickconv::detail
