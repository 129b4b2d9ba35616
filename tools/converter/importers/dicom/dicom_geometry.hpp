// A DICOM header's geometry through GDCM, frame by frame: positions,
// orientations, pixel spacing, slice thickness and spacing, and the value
// rescale. Enhanced multi-frame objects keep them in the Per-frame / Shared
// Functional Groups; RT Dose objects give frame offsets along the normal
// (Grid Frame Offset Vector); classic objects have one Image Position
// (Patient) per file.
//
//   BRICKFMT_RETURN_IF_ERROR(read_geometry(file.GetDataSet(), image_position_text, object));
#pragma once

#include <gdcmDataSet.h>

#include <string>

#include "brickfmt/status.hpp"
#include "dicom_series.hpp"

namespace brickconv::detail {

// Fills o.positions, orientations, slopes, intercepts (one per frame),
// pixel_spacing, slice_thickness, spacing_between_slices, rescale_type and
// position_source; frames without geometry are noted in o.notes.
// `ipp_text` is the top-level Image Position (Patient). Errors: kCorrupt (a
// rescale that is not a number).
brickfmt::Status read_geometry(const gdcm::DataSet& ds, const std::string& ipp_text, DicomObject& o);

}  // namespace brickconv::detail
