// One DICOM file's header, read through GDCM up to (not into) Pixel Data,
// after dicom_structure.cpp has checked the whole file is well-formed (GDCM
// aborts on many malformed files) and found where its Pixel Data lie.
//
// Geometry per frame: enhanced multi-frame objects keep positions, orientation
// and rescale in the Per-frame / Shared Functional Groups; RT Dose objects give
// frame offsets along the normal (Grid Frame Offset Vector); classic objects
// have one Image Position (Patient) per file.
#include <gdcmFileMetaInformation.h>
#include <gdcmJPEG2000Codec.h>
#include <gdcmJPEGCodec.h>
#include <gdcmJPEGLSCodec.h>
#include <gdcmRLECodec.h>
#include <gdcmReader.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmStringFilter.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>
#include <gdcmUIDs.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <istream>
#include <span>
#include <sstream>
#include <streambuf>
#include <tuple>

#include "dicom_series.hpp"
#include "importer_common.hpp"

namespace brickconv::detail {

using brickfmt::Result;
using brickfmt::Status;

namespace {

std::mutex& gdcm_mutex() {
  static std::mutex m;
  return m;
}

std::ostringstream& gdcm_sink() {
  static std::ostringstream s;
  return s;
}

const gdcm::Tag kPixelData(0x7fe0, 0x0010);

constexpr const char* kImplicitLE = "1.2.840.10008.1.2";
constexpr const char* kExplicitLE = "1.2.840.10008.1.2.1";
constexpr const char* kExplicitBE = "1.2.840.10008.1.2.2";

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

// Tag, keyword, and whether it is technical (kept without --keep-phi by the
// converter's privacy filter, which lists the same keywords).
struct AttributeName {
  gdcm::Tag tag;
  const char* keyword;
};

constexpr std::uint16_t g(std::uint16_t v) { return v; }

const AttributeName kCopied[] = {
    // Technical.
    {{g(0x0008), g(0x0060)}, "Modality"},
    {{g(0x0008), g(0x0016)}, "SOPClassUID"},
    {{g(0x0008), g(0x0008)}, "ImageType"},
    {{g(0x0020), g(0x0011)}, "SeriesNumber"},
    {{g(0x0028), g(0x0004)}, "PhotometricInterpretation"},
    {{g(0x0028), g(0x0002)}, "SamplesPerPixel"},
    {{g(0x0028), g(0x0010)}, "Rows"},
    {{g(0x0028), g(0x0011)}, "Columns"},
    {{g(0x0028), g(0x0100)}, "BitsAllocated"},
    {{g(0x0028), g(0x0101)}, "BitsStored"},
    {{g(0x0028), g(0x0102)}, "HighBit"},
    {{g(0x0028), g(0x0103)}, "PixelRepresentation"},
    {{g(0x0028), g(0x0006)}, "PlanarConfiguration"},
    {{g(0x0028), g(0x0008)}, "NumberOfFrames"},
    {{g(0x0028), g(0x1050)}, "WindowCenter"},
    {{g(0x0028), g(0x1051)}, "WindowWidth"},
    {{g(0x0028), g(0x2110)}, "LossyImageCompression"},
    {{g(0x0028), g(0x2112)}, "LossyImageCompressionRatio"},
    {{g(0x0018), g(0x0050)}, "SliceThickness"},
    {{g(0x0018), g(0x0088)}, "SpacingBetweenSlices"},
    {{g(0x0018), g(0x0060)}, "KVP"},
    {{g(0x0018), g(0x1210)}, "ConvolutionKernel"},
    {{g(0x0018), g(0x0087)}, "MagneticFieldStrength"},
    {{g(0x0018), g(0x0080)}, "RepetitionTime"},
    {{g(0x0018), g(0x0081)}, "EchoTime"},
    {{g(0x3004), g(0x0002)}, "DoseUnits"},
    // Identifying (withheld without --keep-phi).
    {{g(0x0010), g(0x0010)}, "PatientName"},
    {{g(0x0010), g(0x0020)}, "PatientID"},
    {{g(0x0010), g(0x0030)}, "PatientBirthDate"},
    {{g(0x0010), g(0x0040)}, "PatientSex"},
    {{g(0x0010), g(0x1010)}, "PatientAge"},
    {{g(0x0008), g(0x0020)}, "StudyDate"},
    {{g(0x0008), g(0x0030)}, "StudyTime"},
    {{g(0x0008), g(0x0021)}, "SeriesDate"},
    {{g(0x0008), g(0x0031)}, "SeriesTime"},
    {{g(0x0008), g(0x0022)}, "AcquisitionDate"},
    {{g(0x0008), g(0x0050)}, "AccessionNumber"},
    {{g(0x0008), g(0x0070)}, "Manufacturer"},
    {{g(0x0008), g(0x1090)}, "ManufacturerModelName"},
    {{g(0x0008), g(0x0080)}, "InstitutionName"},
    {{g(0x0008), g(0x0081)}, "InstitutionAddress"},
    {{g(0x0008), g(0x0090)}, "ReferringPhysicianName"},
    {{g(0x0008), g(0x1050)}, "PerformingPhysicianName"},
    {{g(0x0008), g(0x1070)}, "OperatorsName"},
    {{g(0x0008), g(0x1010)}, "StationName"},
    {{g(0x0008), g(0x1030)}, "StudyDescription"},
    {{g(0x0008), g(0x103e)}, "SeriesDescription"},
    {{g(0x0018), g(0x1030)}, "ProtocolName"},
    {{g(0x0018), g(0x1000)}, "DeviceSerialNumber"},
    {{g(0x0018), g(0x0015)}, "BodyPartExamined"},
    {{g(0x0020), g(0x0010)}, "StudyID"},
    {{g(0x0020), g(0x000d)}, "StudyInstanceUID"},
    {{g(0x0020), g(0x000e)}, "SeriesInstanceUID"},
    {{g(0x0020), g(0x0052)}, "FrameOfReferenceUID"},
};

bool gdcm_decodes(const gdcm::TransferSyntax& ts) {
  // Called under GdcmGuard: the codecs are built once.
  static gdcm::JPEGCodec jpeg;
  static gdcm::JPEGLSCodec jpegls;
  static gdcm::JPEG2000Codec j2k;
  static gdcm::RLECodec rle;
  return jpeg.CanDecode(ts) || jpegls.CanDecode(ts) || j2k.CanDecode(ts) || rle.CanDecode(ts);
}

// Native pixel data must hold every frame; compressed ones must be encapsulated.
void check_pixel_layout(const DicomLayout& layout, DicomObject& o) {
  o.value_offset = layout.pixel_value_offset;
  o.value_length = layout.pixel_value_length;
  if (o.native && layout.encapsulated) {
    o.defect = "encapsulated Pixel Data in the native transfer syntax " + o.transfer_syntax;
  } else if (!o.native && !layout.encapsulated) {
    o.defect = "Pixel Data not encapsulated in the compressed transfer syntax " + o.transfer_syntax;
  } else if (layout.truncated) {
    o.defect = "the file is truncated: it ends inside the Pixel Data";
  } else if (o.native && layout.pixel_value_length < o.frame_bytes() * o.frames) {
    o.defect = "Pixel Data holds " + std::to_string(layout.pixel_value_length) + " bytes; " + std::to_string(o.frames) +
               " frame(s) of " + std::to_string(o.columns) + "x" + std::to_string(o.rows) + " need " +
               std::to_string(o.frame_bytes() * o.frames);
  } else if (!o.native && layout.fragments.empty()) {
    o.defect = "encapsulated Pixel Data without fragments";  // the first item is the offset table
  } else if (!o.native && (o.rle || o.frames > 1) && layout.fragments.size() != o.frames) {
    // RLE has one fragment per frame; so must other multi-frame data here (GDCM
    // asserts when frames and fragments disagree).
    o.defect = "compressed Pixel Data in " + std::to_string(layout.fragments.size()) + " fragments for " +
               std::to_string(o.frames) + " frame(s); one fragment per frame is read";
  }
  o.fragments = layout.fragments;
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

// A std::istream over a ByteSource, so that GDCM reads what the importer
// reads (a file, or bytes in memory) through the same seam.
class SourceStreamBuf final : public std::streambuf {
 public:
  explicit SourceStreamBuf(const ByteSource& source) : source_(source), buf_(64 << 10) {}
  const std::string& error() const { return error_; }

 protected:
  int_type underflow() override {
    if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
    const std::uint64_t at = start_ + static_cast<std::uint64_t>(egptr() - eback());
    auto n = source_.read_some(at, std::as_writable_bytes(std::span(buf_)));
    if (!n) error_ = n.status().message();
    start_ = at;
    const std::size_t got = n ? *n : 0;
    setg(buf_.data(), buf_.data(), buf_.data() + got);
    return got ? traits_type::to_int_type(buf_[0]) : traits_type::eof();
  }
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
    const std::int64_t here = static_cast<std::int64_t>(start_) + (gptr() - eback());
    const std::int64_t base = dir == std::ios_base::beg   ? 0
                              : dir == std::ios_base::cur ? here
                                                          : static_cast<std::int64_t>(source_.size());
    return seekpos(pos_type(off_type(base + off)), std::ios_base::in);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode) override {
    const std::int64_t p = static_cast<std::int64_t>(pos);
    if (p < 0 || static_cast<std::uint64_t>(p) > source_.size()) return pos_type(off_type(-1));
    start_ = static_cast<std::uint64_t>(p);
    setg(buf_.data(), buf_.data(), buf_.data());  // empty: the next read fills from the new position
    return pos;
  }

 private:
  const ByteSource& source_;
  std::vector<char> buf_;
  std::uint64_t start_ = 0;  // source offset of buf_[0]
  std::string error_;
};

// Header values as text, their padding (spaces, NULs) trimmed; binary VRs
// through GDCM's StringFilter, which knows the byte order.
class HeaderText {
 public:
  explicit HeaderText(const gdcm::File& f) : ds_(f.GetDataSet()) { sf_.SetFile(f); }
  std::string operator()(std::uint16_t gr, std::uint16_t el) const {
    const gdcm::Tag t(gr, el);
    if (!ds_.FindDataElement(t)) return std::string();
    std::string s = sf_.ToString(t);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
    return std::string(trim(s));
  }

 private:
  const gdcm::DataSet& ds_;
  gdcm::StringFilter sf_;
};

// The transfer syntax: its name, whether it is native, and whether GDCM decodes it.
void describe_transfer_syntax(const DicomLayout& layout, const gdcm::TransferSyntax& ts, DicomObject& o) {
  o.transfer_syntax = layout.transfer_syntax;
  gdcm::UIDs uid;
  o.transfer_syntax_name = uid.SetFromUID(o.transfer_syntax.c_str()) && uid.GetName() ? uid.GetName() : "unknown";
  o.native = o.transfer_syntax == kImplicitLE || o.transfer_syntax == kExplicitLE || o.transfer_syntax == kExplicitBE;
  o.big_endian = o.transfer_syntax == kExplicitBE;
  o.rle = o.transfer_syntax == "1.2.840.10008.1.2.5";
  o.transfer_syntax_lossy = ts.IsValid() && !o.native && ts.IsLossy();
  o.decodable = o.native || (ts.IsValid() && gdcm_decodes(ts));
}

// Rows, Columns, samples, bits and frames: 16-bit numbers, defaults filled.
Status read_pixel_fields(const HeaderText& text, DicomObject& o) {
  const std::string where = "'" + o.path + "': ";
  auto us = [&](std::uint16_t el, std::uint32_t fallback) -> std::optional<std::uint32_t> {
    const std::string v = text(0x0028, el);
    if (v.empty()) return fallback;
    auto n = parse_uint(v);
    if (!n || *n > 0xffff) return std::nullopt;
    return static_cast<std::uint32_t>(*n);
  };
  struct Field {
    std::uint16_t el;
    std::uint32_t fallback;
    std::uint32_t* dst;
    const char* name;
  };
  const Field fields[] = {{0x0010, 0, &o.rows, "Rows"},
                          {0x0011, 0, &o.columns, "Columns"},
                          {0x0002, 1, &o.samples, "Samples per Pixel"},
                          {0x0100, 0, &o.bits_allocated, "Bits Allocated"},
                          {0x0101, 0, &o.bits_stored, "Bits Stored"},
                          {0x0102, 0, &o.high_bit, "High Bit"},
                          {0x0006, 0, &o.planar, "Planar Configuration"}};
  for (const Field& fl : fields) {
    auto v = us(fl.el, fl.fallback);
    if (!v) return brickfmt::corrupt(where + fl.name + " '" + text(0x0028, fl.el) + "' is not a 16-bit number");
    *fl.dst = *v;
  }
  if (text(0x0028, 0x0101).empty()) o.bits_stored = o.bits_allocated;
  if (text(0x0028, 0x0102).empty() && o.bits_stored > 0) o.high_bit = o.bits_stored - 1;
  o.is_signed = text(0x0028, 0x0103) == "1";
  const std::string frames = text(0x0028, 0x0008);
  if (!frames.empty()) {
    auto n = parse_int(frames);
    if (!n || *n < 1 || static_cast<std::uint64_t>(*n) > kMaxDataFiles)
      return brickfmt::corrupt(where + "Number of Frames '" + frames + "' is not 1.." + std::to_string(kMaxDataFiles));
    o.frames = static_cast<std::uint64_t>(*n);
  }
  return Status::ok();
}

}  // namespace

GdcmGuard::GdcmGuard() : lock_(gdcm_mutex()) {
  static std::once_flag once;
  std::call_once(once, [] {
    gdcm::Trace::SetStream(gdcm_sink());
    gdcm::Trace::SetWarningStream(gdcm_sink());
    gdcm::Trace::SetErrorStream(gdcm_sink());
    gdcm::Trace::SetDebugStream(gdcm_sink());
    gdcm::Trace::DebugOff();
  });
  gdcm_sink().str("");
  gdcm_sink().clear();
}

GdcmGuard::~GdcmGuard() { gdcm_sink().str(""); }

std::string GdcmGuard::messages() const {
  // GDCM writes "Error: In <source>, line N, function <f>\n<message>\n\n": keep the messages.
  std::string out;
  const std::string text = gdcm_sink().str();  // the views below point into it: keep it alive
  for (std::string_view line : split_lines(text)) {
    line = trim(line);
    if (line.empty() || line.starts_with("Warning: In ") || line.starts_with("Error: In ") ||
        line.starts_with("Debug: In "))
      continue;
    if (out.find(line) != std::string::npos) continue;
    out += (out.empty() ? "" : "; ") + std::string(line);
    if (out.size() > 400) break;
  }
  return out;
}

Result<std::optional<DicomObject>> read_dicom_header(const InputFiles& files, const std::string& path, bool named,
                                                     DicomIdentity* seen) {
  BRICKFMT_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> file, files.open(path));
  std::array<std::byte, 132> head{};
  const bool magic =
      file->size() >= 132 && file->read_exact(0, head).is_ok() && std::memcmp(&head[128], "DICM", 4) == 0;
  if (!magic) {
    if (!named) return std::optional<DicomObject>();
    return brickfmt::corrupt("'" + path +
                             "': not a DICOM file (no 'DICM' at byte 128; files without the Part 10 "
                             "preamble and File Meta Information are not read)");
  }
  GdcmGuard guard;
  BRICKFMT_ASSIGN_OR_RETURN(DicomLayout layout, check_dicom_structure(*file, seen));
  DicomObject o;
  o.path = path;
  o.sop_class_uid = layout.media_storage_sop_class;
  if (!layout.has_pixel_data) return std::optional<DicomObject>(std::move(o));  // DICOMDIR, SR, ...

  SourceStreamBuf buf(*file);
  std::istream stream(&buf);
  gdcm::Reader reader;
  reader.SetStream(stream);
  const std::set<gdcm::Tag> skip{kPixelData, gdcm::Tag(0x7fe0, 0x0008), gdcm::Tag(0x7fe0, 0x0009)};
  if (!reader.ReadUpToTag(kPixelData, skip)) {
    std::string said = guard.messages();
    if (!buf.error().empty()) said += (said.empty() ? "" : "; ") + buf.error();
    return brickfmt::corrupt("'" + path + "': GDCM cannot read the header" + (said.empty() ? "" : " (" + said + ")"));
  }
  const gdcm::File& f = reader.GetFile();
  const HeaderText text(f);
  describe_transfer_syntax(layout, f.GetHeader().GetDataSetTransferSyntax(), o);
  o.sop_class_uid = text(0x0008, 0x0016);
  o.sop_instance_uid = text(0x0008, 0x0018);
  o.series_uid = text(0x0020, 0x000e);
  o.modality = text(0x0008, 0x0060);
  o.series_number = parse_int(text(0x0020, 0x0011));
  o.instance_number = parse_int(text(0x0020, 0x0013));
  o.photometric = text(0x0028, 0x0004);
  BRICKFMT_RETURN_IF_ERROR(read_pixel_fields(text, o));
  o.lossy = o.transfer_syntax_lossy || text(0x0028, 0x2110) == "01";

  o.has_pixel_data = o.rows > 0 && o.columns > 0;
  if (o.has_pixel_data) check_pixel_layout(layout, o);
  if (!o.has_pixel_data) return std::optional<DicomObject>(std::move(o));

  BRICKFMT_RETURN_IF_ERROR(read_geometry(f.GetDataSet(), text(0x0020, 0x0032), o));
  for (const AttributeName& a : kCopied) {
    const std::string v = text(a.tag.GetGroup(), a.tag.GetElement());
    if (!v.empty()) brickfmt::set_metadata(o.attributes, std::string("dicom.") + a.keyword, v);
  }
  brickfmt::set_metadata(o.attributes, "dicom.TransferSyntaxUID", o.transfer_syntax);
  if (auto iop = o.orientations[0])
    brickfmt::set_metadata(o.attributes, "dicom.ImageOrientationPatient", format_doubles(*iop));
  if (o.pixel_spacing) brickfmt::set_metadata(o.attributes, "dicom.PixelSpacing", format_doubles(*o.pixel_spacing));
  return std::optional<DicomObject>(std::move(o));
}

}  // namespace brickconv::detail
