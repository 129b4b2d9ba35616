#include "chunked_input.hpp"

#include <cstring>

#include "importer_common.hpp"

namespace brickconv::detail {

brickfmt::Status ChunkedInput::read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) {
  BRICKFMT_RETURN_IF_ERROR(check_slab_request(desc(), z0, nz, out.size()));
  const std::size_t elem = brickfmt::voxel_type_size(desc().type);
  if (planes_.size() == 1) {
    const std::uint64_t slice_bytes = desc().dims[0] * desc().dims[1] * desc().voxel_bytes();
    BRICKFMT_RETURN_IF_ERROR(planes_[0].read(z0 * slice_bytes, out));
    if (swap_) swap_bytes(out, elem);
    return brickfmt::Status::ok();
  }
  // One stream per component plane, each read forwards; then interleave.
  const std::size_t n = planes_.size();
  const std::uint64_t slice = desc().dims[0] * desc().dims[1] * elem;
  scratch_.resize(out.size() / n);
  for (std::size_t c = 0; c < n; ++c) {
    BRICKFMT_RETURN_IF_ERROR(planes_[c].read(z0 * slice, scratch_));
    if (swap_) swap_bytes(scratch_, elem);
    const std::size_t voxels = scratch_.size() / elem;
    for (std::size_t v = 0; v < voxels; ++v) std::memcpy(&out[(v * n + c) * elem], &scratch_[v * elem], elem);
  }
  return brickfmt::Status::ok();
}

}  // namespace brickconv::detail
