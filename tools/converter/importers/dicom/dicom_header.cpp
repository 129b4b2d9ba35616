// One DICOM file's header, read through GDCM up to (not into) Pixel Data,
// after dicom_structure.cpp has checked the whole file is well-formed (GDCM
// aborts on many malformed files) and found where its Pixel Data lie. GDCM
// reads the file's ByteSource through a std::istream (SourceStreamBuf), so a
// file in memory is read as one on disk; its geometry: dicom_geometry.cpp.
#include <gdcmFileMetaInformation.h>
#include <gdcmJPEG2000Codec.h>
#include <gdcmJPEGCodec.h>
#include <gdcmJPEGLSCodec.h>
#include <gdcmRLECodec.h>
#include <gdcmReader.h>
#include <gdcmStringFilter.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>
#include <gdcmUIDs.h>

#include <cstring>
#include <istream>
#include <span>
#include <sstream>
#include <streambuf>

#include "dicom_geometry.hpp"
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
