// The DICOM importer's VolumeInput: one frame per z, read from its file
// through the byte-source seam: native pixel data straight from the offset
// the header walk found, RLE decoded here (dicom_codecs.cpp), JPEG, JPEG-LS
// and JPEG 2000 frames through GDCM's codecs fed the frame's own fragments;
// then only the significant bits kept, and the rescale applied when planned.
//
//   return make_dicom_input(files, std::move(desc), std::move(objects), std::move(stack.slices), stored, plan,
//   warnings);
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "dicom_series.hpp"
#include "volume_input.hpp"

namespace brickconv::detail {

std::unique_ptr<VolumeInput> make_dicom_input(FilesPtr files, brickfmt::VolumeDesc desc,
                                              std::vector<DicomObject> objects, std::vector<SliceRef> slices,
                                              brickfmt::VoxelType stored, RescalePlan plan,
                                              std::vector<std::string> warnings);

}  // namespace brickconv::detail
