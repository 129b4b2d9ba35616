#include "dicom_geometry.hpp"

#include <gdcmSequenceOfItems.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "importer_common.hpp"

namespace brickconv::detail {

using brickfmt::Result;
using brickfmt::Status;

namespace {

// A value as text, its padding (spaces, NULs) trimmed. Values of binary VRs
// (US, ...) only through StringFilter, which knows the byte order.
std::string raw_text(const gdcm::DataSet& ds, const gdcm::Tag& t) {
  if (!ds.FindDataElement(t)) return {};
  const gdcm::ByteValue* bv = ds.GetDataElement(t).GetByteValue();
  if (!bv || !bv->GetPointer()) return {};
  std::string s(bv->GetPointer(), bv->GetLength());
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return std::string(trim(s));
}

// Numbers of a multi-valued DS/IS text ("1.5\2.5"); nullopt unless exactly n.
std::optional<std::vector<double>> numbers(const std::string& text, std::size_t n) {
  if (text.empty()) return std::nullopt;
  std::string spaced = text;
  std::replace(spaced.begin(), spaced.end(), '\\', ' ');
  auto v = parse_doubles(spaced);
  if (!v || v->size() != n) return std::nullopt;
  for (double d : *v) {
    if (!std::isfinite(d)) return std::nullopt;
  }
  return v;
}

std::optional<double> number(const std::string& text) {
  auto v = numbers(text, 1);
  return v ? std::optional<double>((*v)[0]) : std::nullopt;
}

// The first item of sequence `seq` in `ds` (kept alive by `holder`), or null.
const gdcm::DataSet* first_item(const gdcm::DataSet& ds, const gdcm::Tag& seq,
                                gdcm::SmartPointer<gdcm::SequenceOfItems>& holder) {
  if (!ds.FindDataElement(seq)) return nullptr;
  holder = ds.GetDataElement(seq).GetValueAsSQ();
  if (!holder || holder->GetNumberOfItems() == 0) return nullptr;
  return &holder->GetItem(1).GetNestedDataSet();
}

// `attr` inside the first item of functional-group macro `macro` of `group`.
std::string macro_text(const gdcm::DataSet* group, const gdcm::Tag& macro, const gdcm::Tag& attr) {
  if (!group) return {};
  gdcm::SmartPointer<gdcm::SequenceOfItems> sq;
  const gdcm::DataSet* item = first_item(*group, macro, sq);
  return item ? raw_text(*item, attr) : std::string();
}

const gdcm::Tag kPlanePosition(0x0020, 0x9113), kPlaneOrientation(0x0020, 0x9116);
const gdcm::Tag kPixelMeasures(0x0028, 0x9110), kValueTransform(0x0028, 0x9145);
const gdcm::Tag kIPP(0x0020, 0x0032), kIOP(0x0020, 0x0037), kPixelSpacing(0x0028, 0x0030);
const gdcm::Tag kThickness(0x0018, 0x0050), kBetween(0x0018, 0x0088);
const gdcm::Tag kIntercept(0x0028, 0x1052), kSlope(0x0028, 0x1053), kRescaleType(0x0028, 0x1054);

// An enhanced object's Shared and Per-frame Functional Groups (either may be
// absent): a value is the frame's own, else the shared one, else the
// top-level attribute.
class FunctionalGroups {
 public:
  FunctionalGroups(const gdcm::DataSet& ds, DicomObject& o) : ds_(ds) {
    const gdcm::Tag kShared(0x5200, 0x9229), kPerFrame(0x5200, 0x9230);
    shared_ = first_item(ds, kShared, shared_sq_);
    if (ds.FindDataElement(kPerFrame)) per_frame_sq_ = ds.GetDataElement(kPerFrame).GetValueAsSQ();
    per_frame_ = per_frame_sq_ && per_frame_sq_->GetNumberOfItems() > 0;
    if (per_frame_ && per_frame_sq_->GetNumberOfItems() != o.frames) {
      o.notes.push_back("'" + o.path + "': the Per-frame Functional Groups hold " +
                        std::to_string(per_frame_sq_->GetNumberOfItems()) + " items for " + std::to_string(o.frames) +
                        " frames; they are ignored");
      per_frame_ = false;
    }
  }
  const gdcm::DataSet* frame(std::uint64_t f) const {
    return per_frame_ ? &per_frame_sq_->GetItem(static_cast<gdcm::SequenceOfItems::SizeType>(f + 1)).GetNestedDataSet()
                      : nullptr;
  }
  const gdcm::DataSet* shared() const { return shared_; }
  std::string value(std::uint64_t f, const gdcm::Tag& macro, const gdcm::Tag& attr) const {
    std::string v = macro_text(frame(f), macro, attr);
    if (v.empty()) v = macro_text(shared_, macro, attr);
    if (v.empty()) v = raw_text(ds_, attr);
    return v;
  }

 private:
  const gdcm::DataSet& ds_;
  gdcm::SmartPointer<gdcm::SequenceOfItems> shared_sq_, per_frame_sq_;
  const gdcm::DataSet* shared_ = nullptr;
  bool per_frame_ = false;
};

// Pixel spacing, slice thickness and spacing, rescale type (the first frame's).
void read_measures(const gdcm::DataSet& ds, const FunctionalGroups& groups, DicomObject& o) {
  if (auto ps = numbers(groups.value(0, kPixelMeasures, kPixelSpacing), 2)) {
    o.pixel_spacing = std::array<double, 2>{(*ps)[0], (*ps)[1]};
    o.pixel_spacing_source = "PixelSpacing";
  } else if (auto ips = numbers(raw_text(ds, gdcm::Tag(0x0018, 0x1164)), 2)) {
    o.pixel_spacing = std::array<double, 2>{(*ips)[0], (*ips)[1]};
    o.pixel_spacing_source = "ImagerPixelSpacing (at the detector; no Pixel Spacing)";
  }
  o.slice_thickness = number(groups.value(0, kPixelMeasures, kThickness));
  o.spacing_between_slices = number(groups.value(0, kPixelMeasures, kBetween));
  o.rescale_type = groups.value(0, kValueTransform, kRescaleType);
}

// Each frame's orientation, position and rescale; returns how many frames
// carry a position of their own (Plane Position Sequence).
Result<std::size_t> read_frames(const FunctionalGroups& groups, const std::string& ipp_text,
                                std::optional<double> dose_scaling, DicomObject& o) {
  const std::string where = "'" + o.path + "': ";
  o.positions.resize(o.frames);
  o.orientations.resize(o.frames);
  o.slopes.assign(o.frames, 1.0);
  o.intercepts.assign(o.frames, 0.0);
  std::size_t per_frame_positions = 0;
  for (std::uint64_t f = 0; f < o.frames; ++f) {
    if (auto iop = numbers(groups.value(f, kPlaneOrientation, kIOP), 6)) {
      Vec6d v{};
      std::copy(iop->begin(), iop->end(), v.begin());
      o.orientations[f] = v;
    }
    std::string pos_text = macro_text(groups.frame(f), kPlanePosition, kIPP);
    if (!pos_text.empty()) ++per_frame_positions;
    if (pos_text.empty() && o.frames == 1) pos_text = ipp_text;
    if (pos_text.empty()) pos_text = macro_text(groups.shared(), kPlanePosition, kIPP);
    if (auto p = numbers(pos_text, 3)) o.positions[f] = std::array<double, 3>{(*p)[0], (*p)[1], (*p)[2]};
    const std::string slope = groups.value(f, kValueTransform, kSlope);
    const std::string intercept = groups.value(f, kValueTransform, kIntercept);
    if (!slope.empty()) {
      auto s = number(slope);
      if (!s) return brickfmt::corrupt(where + "Rescale Slope '" + slope + "' is not a number");
      o.slopes[f] = *s;
    } else if (dose_scaling) {
      o.slopes[f] = *dose_scaling;
    }
    if (!intercept.empty()) {
      auto b = number(intercept);
      if (!b) return brickfmt::corrupt(where + "Rescale Intercept '" + intercept + "' is not a number");
      o.intercepts[f] = *b;
    }
  }
  return per_frame_positions;
}

// A multi-frame object without per-frame positions: its frames placed along
// the slice normal from Image Position, by Grid Frame Offset Vector (RT Dose)
// or by the slice spacing.
void place_frames_along_normal(const std::string& ipp_text, const std::vector<double>& grid_offsets, DicomObject& o) {
  auto base = numbers(ipp_text, 3);
  const auto& iop = o.orientations[0];
  if (!base || !iop) {
    std::fill(o.positions.begin(), o.positions.end(), std::nullopt);
    o.position_source = "";
    return;
  }
  const double n[3] = {(*iop)[1] * (*iop)[5] - (*iop)[2] * (*iop)[4], (*iop)[2] * (*iop)[3] - (*iop)[0] * (*iop)[5],
                       (*iop)[0] * (*iop)[4] - (*iop)[1] * (*iop)[3]};
  double step = 0;
  if (grid_offsets.empty()) {
    step = o.spacing_between_slices.value_or(o.slice_thickness.value_or(1.0));
    o.notes.push_back("'" + o.path + "': its " + std::to_string(o.frames) +
                      " frames carry no positions; they are stacked in file order along the slice normal, " +
                      format_double(step) + " apart (from " +
                      (o.spacing_between_slices ? "Spacing Between Slices"
                       : o.slice_thickness      ? "Slice Thickness"
                                                : "nothing: 1 assumed") +
                      ")");
    o.position_source = "ImagePositionPatient + frame index x spacing";
  } else {
    o.position_source = "ImagePositionPatient + GridFrameOffsetVector";
  }
  for (std::uint64_t f = 0; f < o.frames; ++f) {
    const double off = grid_offsets.empty() ? step * static_cast<double>(f) : grid_offsets[f] - grid_offsets[0];
    o.positions[f] = std::array<double, 3>{(*base)[0] + off * n[0], (*base)[1] + off * n[1], (*base)[2] + off * n[2]};
  }
}

}  // namespace

// Positions, orientations, rescale and spacing, frame by frame.
Status read_geometry(const gdcm::DataSet& ds, const std::string& ipp_text, DicomObject& o) {
  const FunctionalGroups groups(ds, o);
  read_measures(ds, groups, o);
  // RT Dose scales its values by Dose Grid Scaling, not Rescale Slope.
  std::optional<double> dose_scaling;
  if (o.modality == "RTDOSE") dose_scaling = number(raw_text(ds, gdcm::Tag(0x3004, 0x000e)));
  std::vector<double> grid_offsets;
  if (o.frames > 1) {
    if (auto v = numbers(raw_text(ds, gdcm::Tag(0x3004, 0x000c)), o.frames)) grid_offsets = *v;
  }
  BRICKFMT_ASSIGN_OR_RETURN(const std::size_t per_frame_positions, read_frames(groups, ipp_text, dose_scaling, o));
  if (dose_scaling && raw_text(ds, kSlope).empty()) o.rescale_type = "dose (DoseGridScaling)";
  o.position_source =
      per_frame_positions == o.frames && o.frames > 1 ? "PlanePositionSequence (per frame)" : "ImagePositionPatient";
  if (o.frames > 1 && per_frame_positions < o.frames) place_frames_along_normal(ipp_text, grid_offsets, o);
  return Status::ok();
}

}  // namespace brickconv::detail
