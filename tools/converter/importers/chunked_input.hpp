// The one VolumeInput of the formats whose voxels are plain bytes in files
// (raw, NRRD, MetaImage, NIfTI): stored x fastest, in one stream with the
// components interleaved, or in one stream per component plane (NIfTI's
// dim[5] vectors), each swapped to native byte order on the way out.
//
//   std::vector<ChunkedData> planes;
//   planes.push_back(std::move(data));
//   return std::unique_ptr<VolumeInput>(new ChunkedInput("nrrd", std::move(desc), std::move(planes), swap));
#pragma once

#include <string_view>
#include <vector>

#include "data_source.hpp"
#include "described_input.hpp"

namespace brickconv::detail {

class ChunkedInput final : public DescribedInput {
 public:
  // `format` must outlive the input (a literal). planes.size() is 1
  // (interleaved) or desc.components / (components per plane voxel).
  ChunkedInput(std::string_view format, brickfmt::VolumeDesc desc, std::vector<ChunkedData> planes, bool swap)
      : DescribedInput(format, std::move(desc)), planes_(std::move(planes)), swap_(swap) {}
  brickfmt::Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override;

 private:
  std::vector<ChunkedData> planes_;
  bool swap_;
  std::vector<std::byte> scratch_;
};

}  // namespace brickconv::detail
