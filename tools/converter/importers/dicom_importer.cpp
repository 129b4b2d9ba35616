// DICOM series through GDCM. open_dicom reads every file's header (never its
// pixels), groups the files by Series Instance UID, picks one series, checks it
// is one volume (same pixel layout, one orientation, distinct positions), and
// orders its slices by Image Position (Patient) along the slice normal.
// read_slab then reads one frame per z, never more: native (uncompressed)
// pixel data straight from the file at the offset the header walk found;
// JPEG, JPEG-LS and JPEG 2000 frames through GDCM's codecs, fed the frame's
// own fragments (also for multi-frame objects); RLE decoded here
// (dicom_codecs.cpp), since GDCM's RLE codec aborts on damaged data.
// Third-party exceptions stop here.
#include <gdcmDataElement.h>
#include <gdcmFragment.h>
#include <gdcmJPEG2000Codec.h>
#include <gdcmJPEGCodec.h>
#include <gdcmJPEGLSCodec.h>
#include <gdcmPhotometricInterpretation.h>
#include <gdcmSequenceOfFragments.h>
#include <gdcmTransferSyntax.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <type_traits>

#include "data_source.hpp"
#include "dicom_series.hpp"
#include "importer_common.hpp"
#include "importers.hpp"

namespace brickconv {
namespace {

using brickfmt::Status;
using brickfmt::VoxelType;
using namespace detail;
namespace fs = std::filesystem;

template <class F>
void visit_type(VoxelType t, F&& f) {
  switch (t) {
    case VoxelType::kU8:
      return f(std::uint8_t{});
    case VoxelType::kI8:
      return f(std::int8_t{});
    case VoxelType::kU16:
      return f(std::uint16_t{});
    case VoxelType::kI16:
      return f(std::int16_t{});
    case VoxelType::kU32:
      return f(std::uint32_t{});
    case VoxelType::kI32:
      return f(std::int32_t{});
    case VoxelType::kU64:
      return f(std::uint64_t{});
    case VoxelType::kI64:
      return f(std::int64_t{});
    case VoxelType::kF32:
      return f(float{});
    case VoxelType::kF64:
      return f(double{});
  }
}

// Keeps the significant bits (Bits Stored, ending at High Bit) of every
// sample, sign-extended when signed: bits above may hold overlays or garbage.
template <class T>
void normalize_bits(std::span<std::byte> data, unsigned bits_stored, unsigned high_bit, bool is_signed) {
  using U = std::make_unsigned_t<T>;
  const unsigned shift = high_bit + 1 - bits_stored;
  const U mask = static_cast<U>((std::uint64_t{1} << bits_stored) - 1);
  for (std::size_t i = 0; i + sizeof(U) <= data.size(); i += sizeof(U)) {
    U v;
    std::memcpy(&v, &data[i], sizeof v);
    v = static_cast<U>((v >> shift) & mask);
    if (is_signed && ((v >> (bits_stored - 1)) & 1u)) v = static_cast<U>(v | static_cast<U>(~mask));
    std::memcpy(&data[i], &v, sizeof v);
  }
}

// physical = stored × slope + intercept, exactly in integers when the plan chose an integer type.
template <class In, class Out>
void rescale_values(std::span<const std::byte> in, std::span<std::byte> out, double slope, double intercept) {
  const std::size_t n = in.size() / sizeof(In);
  for (std::size_t i = 0; i < n; ++i) {
    In x;
    std::memcpy(&x, &in[i * sizeof(In)], sizeof x);
    Out y;
    if constexpr (std::is_integral_v<Out>) {
      y = static_cast<Out>(static_cast<std::int64_t>(slope) * static_cast<std::int64_t>(x) +
                           static_cast<std::int64_t>(intercept));
    } else {
      y = static_cast<Out>(slope * static_cast<double>(x) + intercept);
    }
    std::memcpy(&out[i * sizeof(Out)], &y, sizeof y);
  }
}

// RRR…GGG…BBB → RGBRGB… for one frame.
void interleave_planes(std::span<std::byte> frame, std::size_t samples, std::size_t elem, std::vector<std::byte>& tmp) {
  tmp.assign(frame.begin(), frame.end());
  const std::size_t pixels = frame.size() / (samples * elem);
  for (std::size_t s = 0; s < samples; ++s) {
    for (std::size_t p = 0; p < pixels; ++p)
      std::memcpy(&frame[(p * samples + s) * elem], &tmp[(s * pixels + p) * elem], elem);
  }
}

std::string frame_name(const DicomObject& o, std::uint64_t frame) {
  return "'" + o.path + "'" + (o.frames > 1 ? " frame " + std::to_string(frame + 1) : std::string());
}

class DicomInput final : public VolumeInput {
 public:
  DicomInput(brickfmt::VolumeDesc desc, std::vector<DicomObject> objects, std::vector<SliceRef> slices,
             VoxelType stored, RescalePlan plan, std::vector<std::string> warnings)
      : desc_(std::move(desc)),
        objects_(std::move(objects)),
        slices_(std::move(slices)),
        stored_(stored),
        plan_(plan),
        warnings_(std::move(warnings)) {}
  std::string_view format_name() const override { return "dicom"; }
  const brickfmt::VolumeDesc& describe() const override { return desc_; }
  std::vector<std::string> warnings() const override { return warnings_; }

  Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override {
    BRICKFMT_RETURN_IF_ERROR(check_slab_request(desc_, z0, nz, out.size()));
    const std::size_t slice_out = out.size() / std::max<std::uint64_t>(nz, 1);
    try {
      for (std::uint64_t k = 0; k < nz; ++k) {
        const SliceRef& s = slices_[z0 + k];
        const DicomObject& o = objects_[s.object];
        auto dst = out.subspan(k * slice_out, slice_out);
        std::span<std::byte> stored = dst;
        if (plan_.apply) {
          frame_.resize(o.frame_bytes());
          stored = frame_;
        }
        BRICKFMT_RETURN_IF_ERROR(read_frame(s, stored));
        if (plan_.apply) {
          const double slope = o.slopes[s.frame], intercept = o.intercepts[s.frame];
          visit_type(stored_, [&](auto in) {
            visit_type(plan_.out_type,
                       [&](auto outv) { rescale_values<decltype(in), decltype(outv)>(stored, dst, slope, intercept); });
          });
        }
      }
    } catch (const std::bad_alloc&) {
      return brickfmt::out_of_memory("reading DICOM slices " + std::to_string(z0) + "+" + std::to_string(nz) +
                                     ": out of memory");
    } catch (const std::exception& e) {
      return brickfmt::internal_error("reading DICOM slices " + std::to_string(z0) + "+" + std::to_string(nz) + ": " +
                                      e.what());
    }
    return Status::ok();
  }

 private:
  // One frame's stored values: native byte order, samples interleaved, significant bits only.
  Status read_frame(const SliceRef& s, std::span<std::byte> dst) {
    const DicomObject& o = objects_[s.object];
    if (o.native) {
      if (open_object_ != s.object) {
        BRICKFMT_ASSIGN_OR_RETURN(file_, FileHandle::open(o.path));
        open_object_ = s.object;
      }
      BRICKFMT_RETURN_IF_ERROR(file_.read_exact(o.value_offset + s.frame * o.frame_bytes(), dst)
                                   .with_context("reading " + frame_name(o, s.frame) + ": "));
      if (o.big_endian && o.bits_allocated > 8) swap_bytes(dst, o.bits_allocated / 8);
      if (o.samples > 1 && o.planar == 1) interleave_planes(dst, o.samples, o.bits_allocated / 8, tmp_);
    } else if (o.rle) {
      if (open_object_ != s.object) {
        BRICKFMT_ASSIGN_OR_RETURN(file_, FileHandle::open(o.path));
        open_object_ = s.object;
      }
      const auto [offset, length] = o.fragments[s.frame];
      fragment_.resize(length);
      BRICKFMT_RETURN_IF_ERROR(
          file_.read_exact(offset, fragment_).with_context("reading " + frame_name(o, s.frame) + ": "));
      BRICKFMT_RETURN_IF_ERROR(decode_rle_frame(fragment_, o.samples, o.bits_allocated / 8,
                                                std::uint64_t{o.rows} * o.columns, dst, frame_name(o, s.frame) + ": "));
    } else {
      BRICKFMT_RETURN_IF_ERROR(decode_frame(s, dst));
    }
    if (o.bits_stored < o.bits_allocated) {
      visit_type(stored_, [&](auto t) {
        using T = decltype(t);
        if constexpr (std::is_integral_v<T>) normalize_bits<T>(dst, o.bits_stored, o.high_bit, o.is_signed);
      });
    }
    return Status::ok();
  }

  // The codestream header of a frame's first fragment must describe the image
  // the DICOM header does before GDCM decodes it (GDCM overruns its buffer otherwise).
  Status read_fragments(const DicomObject& o, std::size_t object, std::uint64_t frame, const std::string& where) {
    if (open_object_ != object) {
      BRICKFMT_ASSIGN_OR_RETURN(file_, FileHandle::open(o.path));
      open_object_ = object;
    }
    // A multi-frame object has one fragment per frame; a single frame may span several.
    const std::size_t first = o.frames == 1 ? 0 : static_cast<std::size_t>(frame);
    const std::size_t last = o.frames == 1 ? o.fragments.size() : first + 1;
    fragment_.clear();
    fragment_ends_.clear();
    for (std::size_t i = first; i < last; ++i) {
      const auto [offset, length] = o.fragments[i];
      const std::size_t at = fragment_.size();
      fragment_.resize(at + length);
      BRICKFMT_RETURN_IF_ERROR(file_.read_exact(offset, std::span(fragment_).subspan(at)).with_context(where));
      fragment_ends_.push_back(fragment_.size());
    }
    const std::size_t head = fragment_ends_.empty() ? 0 : fragment_ends_[0];  // the first fragment holds the header
    return check_codestream_header(std::span(fragment_).first(head), o.transfer_syntax, o.columns, o.rows, o.samples,
                                   o.bits_allocated, where);
  }

  // JPEG, JPEG-LS and JPEG 2000 frames go straight to GDCM's codec, one frame
  // at a time: gdcm::ImageReader would read (and reinterpret) the whole header
  // and, for multi-frame objects, every frame, and asserts on odd ones.
  Status decode_frame(const SliceRef& s, std::span<std::byte> dst) {
    const DicomObject& o = objects_[s.object];
    const std::string where = frame_name(o, s.frame) + ": ";
    BRICKFMT_RETURN_IF_ERROR(read_fragments(o, s.object, s.frame, where));
    GdcmGuard guard;
    const gdcm::TransferSyntax ts(gdcm::TransferSyntax::GetTSType(o.transfer_syntax.c_str()));
    std::unique_ptr<gdcm::ImageCodec> codec;
    if (gdcm::JPEGLSCodec probe; probe.CanDecode(ts)) {
      codec = std::make_unique<gdcm::JPEGLSCodec>();
    } else if (gdcm::JPEG2000Codec j2k; j2k.CanDecode(ts)) {
      codec = std::make_unique<gdcm::JPEG2000Codec>();
    } else if (gdcm::JPEGCodec jpeg; jpeg.CanDecode(ts)) {
      codec = std::make_unique<gdcm::JPEGCodec>();
    } else {
      return brickfmt::unsupported(where + "no GDCM codec for " + o.transfer_syntax_name);
    }
    const unsigned dims[3] = {o.columns, o.rows, 1};
    codec->SetNumberOfDimensions(2);
    codec->SetDimensions(dims);
    // In GDCM's order: JPEGCodec picks its 8/12/16-bit decoder when given the
    // pixel format, copying the photometric interpretation set before.
    const auto pi = gdcm::PhotometricInterpretation::GetPIType(o.photometric.c_str());
    if (pi == gdcm::PhotometricInterpretation::UNKNOWN)  // GDCM asserts on it
      return brickfmt::unsupported(where + "Photometric Interpretation '" + o.photometric + "' is unknown to GDCM");
    codec->SetPhotometricInterpretation(pi);
    codec->SetPlanarConfiguration(o.planar == 1 ? 1 : 0);
    codec->SetPixelFormat(
        gdcm::PixelFormat(static_cast<unsigned short>(o.samples), static_cast<unsigned short>(o.bits_allocated),
                          static_cast<unsigned short>(o.bits_stored), static_cast<unsigned short>(o.high_bit),
                          static_cast<unsigned short>(o.is_signed ? 1 : 0)));
    codec->SetNeedOverlayCleanup(false);  // the significant bits are kept by read_frame
    gdcm::SmartPointer<gdcm::SequenceOfFragments> fragments = new gdcm::SequenceOfFragments;
    std::size_t begin = 0;
    for (std::size_t end : fragment_ends_) {
      gdcm::Fragment frag;
      frag.SetByteValue(reinterpret_cast<const char*>(fragment_.data() + begin),
                        static_cast<gdcm::VL::Type>(end - begin));
      fragments->AddFragment(frag);
      begin = end;
    }
    gdcm::DataElement in(gdcm::Tag(0x7fe0, 0x0010));
    in.SetValue(*fragments);
    in.SetVLToUndefined();
    gdcm::DataElement out;
    const bool decoded = codec->Decode(in, out);
    const gdcm::ByteValue* bv = out.GetByteValue();
    if (!decoded || !bv || !bv->GetPointer()) {
      const std::string said = guard.messages();
      return brickfmt::corrupt(where + "GDCM cannot decode the frame (" + o.transfer_syntax_name + ")" +
                               (said.empty() ? "" : "; GDCM: " + said));
    }
    if (bv->GetLength() < dst.size())
      return brickfmt::corrupt(where + "GDCM decoded " + std::to_string(bv->GetLength()) + " bytes; the frame has " +
                               std::to_string(dst.size()));
    if (o.samples == 3) {
      const auto decoded_pi = codec->GetPhotometricInterpretation();
      if (decoded_pi != gdcm::PhotometricInterpretation::RGB)
        return brickfmt::unsupported(where + "colour pixel data decode as " +
                                     std::string(decoded_pi.GetString() ? decoded_pi.GetString() : "?") +
                                     "; only RGB is supported (convert with: gdcmconv --raw)");
    }
    std::memcpy(dst.data(), bv->GetPointer(), dst.size());
    if (o.samples > 1 && codec->GetPlanarConfiguration() == 1)
      interleave_planes(dst, o.samples, o.bits_allocated / 8, tmp_);
    return Status::ok();
  }

  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  brickfmt::VolumeDesc desc_;
  std::vector<DicomObject> objects_;
  std::vector<SliceRef> slices_;
  VoxelType stored_;
  RescalePlan plan_;
  std::vector<std::string> warnings_;
  std::size_t open_object_ = kNone;  // file_ holds this object's file
  FileHandle file_;
  std::vector<std::byte> frame_, tmp_, fragment_;
  std::vector<std::size_t> fragment_ends_;  // where each fragment read into fragment_ ends
};

struct InputFile {
  std::string path;
  bool named;  // given by the user, not found in a directory
};

brickfmt::Result<std::vector<InputFile>> collect_files(const std::string& path, const ImportOptions& options) {
  std::vector<std::string> inputs{path};
  inputs.insert(inputs.end(), options.more_inputs.begin(), options.more_inputs.end());
  std::vector<InputFile> files;
  for (const std::string& in : inputs) {
    std::error_code ec;
    const fs::file_status st = fs::status(in, ec);
    if (!fs::exists(st)) return brickfmt::io_error("'" + in + "' does not exist");
    if (fs::is_regular_file(st)) {
      files.push_back({in, true});
    } else if (fs::is_directory(st)) {
      std::vector<std::string> found;
      fs::recursive_directory_iterator it(in, fs::directory_options::skip_permission_denied, ec), end;
      if (ec) return brickfmt::io_error("cannot list directory '" + in + "': " + ec.message());
      for (; it != end; it.increment(ec)) {
        if (ec) return brickfmt::io_error("listing directory '" + in + "': " + ec.message());
        std::error_code fec;
        if (!it->is_regular_file(fec)) continue;
        found.push_back(it->path().string());
        if (found.size() + files.size() > kMaxDataFiles)
          return brickfmt::unsupported("'" + in + "' holds more than " + std::to_string(kMaxDataFiles) + " files");
      }
      std::sort(found.begin(), found.end());
      for (auto& f : found) files.push_back({std::move(f), false});
    } else {
      return brickfmt::io_error("'" + in + "' is neither a file nor a directory");
    }
    if (files.size() > kMaxDataFiles)
      return brickfmt::unsupported("more than " + std::to_string(kMaxDataFiles) + " input files");
  }
  return files;
}

// The pixel layout the importer reads, or why not.
Status check_pixel_format(const DicomObject& o, VoxelType& type) {
  const std::string where = "'" + o.path + "': ";
  if (o.bits_allocated != 8 && o.bits_allocated != 16 && o.bits_allocated != 32)
    return brickfmt::unsupported(where + "Bits Allocated " + std::to_string(o.bits_allocated) +
                                 "; only 8, 16 and 32 are supported");
  if (o.bits_stored < 1 || o.bits_stored > o.bits_allocated || o.high_bit + 1 < o.bits_stored ||
      o.high_bit >= o.bits_allocated)
    return brickfmt::corrupt(where + "Bits Stored " + std::to_string(o.bits_stored) + " and High Bit " +
                             std::to_string(o.high_bit) + " do not fit in Bits Allocated " +
                             std::to_string(o.bits_allocated));
  if (o.samples != 1 && o.samples != 3)
    return brickfmt::unsupported(where + "Samples per Pixel " + std::to_string(o.samples) + "; 1 or 3 are supported");
  static constexpr std::string_view kMono[] = {"MONOCHROME1", "MONOCHROME2", "PALETTE COLOR"};
  const bool mono_ok = std::find(std::begin(kMono), std::end(kMono), o.photometric) != std::end(kMono);
  const bool colour_ok = o.photometric == "RGB" || (!o.native && o.photometric.starts_with("YBR_"));
  if (o.samples == 1 ? !mono_ok : !colour_ok)
    return brickfmt::unsupported(where + "Photometric Interpretation '" + o.photometric + "' with " +
                                 std::to_string(o.samples) +
                                 " sample(s) per pixel is not supported (MONOCHROME1/2, "
                                 "PALETTE COLOR, RGB are; convert with: gdcmconv --raw)");
  if (!o.decodable)
    return brickfmt::unsupported(where + "transfer syntax " + o.transfer_syntax + " (" + o.transfer_syntax_name +
                                 ") is not one GDCM decodes here");
  switch (o.bits_allocated) {
    case 8:
      type = o.is_signed ? VoxelType::kI8 : VoxelType::kU8;
      break;
    case 16:
      type = o.is_signed ? VoxelType::kI16 : VoxelType::kU16;
      break;
    default:
      type = o.is_signed ? VoxelType::kI32 : VoxelType::kU32;
      break;
  }
  return Status::ok();
}

bool has_dicom_magic(const std::string& path) {
  auto head = read_file_head(path, 132);
  return head && head->size() == 132 && head->compare(128, 4, "DICM") == 0;
}

}  // namespace

bool probe_dicom(const std::string& path, std::span<const std::byte> head) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    // A few files are enough to tell a DICOM directory (DICOMDIR sits at the top).
    int looked = 0;
    fs::recursive_directory_iterator it(path, fs::directory_options::skip_permission_denied, ec), end;
    for (; !ec && it != end && looked < 64; it.increment(ec)) {
      std::error_code fec;
      if (!it->is_regular_file(fec)) continue;
      ++looked;
      const std::string p = it->path().string();
      if (ends_with_ci(p, ".dcm") || ends_with_ci(p, ".dicom") || has_dicom_magic(p)) return true;
    }
    return false;
  }
  if (head.empty()) return false;  // a plain file is probed by its head
  if (head.size() >= 132 && std::memcmp(head.data() + 128, "DICM", 4) == 0) return true;
  return ends_with_ci(path, ".dcm") || ends_with_ci(path, ".dicom");
}

OpenResult open_dicom(const std::string& path, const ImportOptions& options) {
  const std::string where = "DICOM input '" + path + "': ";
  BRICKFMT_ASSIGN_OR_RETURN(std::vector<InputFile> files, collect_files(path, options));
  if (files.empty()) return brickfmt::corrupt(where + "no files found");

  std::vector<DicomObject> objects;
  std::size_t not_dicom = 0, no_pixels = 0;
  std::string skipped_example;
  std::vector<std::string> malformed;  // found in a directory: skipped (a missing slice shows as a gap)
  for (const InputFile& f : files) {
    auto read = read_dicom_header(f.path, f.named);
    if (!read) {
      if (f.named) return read.status();
      malformed.push_back(read.status().message());
      continue;
    }
    std::optional<DicomObject>& obj = *read;
    if (!obj || !obj->has_pixel_data) {
      (obj ? no_pixels : not_dicom) += 1;
      if (skipped_example.empty()) skipped_example = f.path;
      if (f.named && files.size() == 1 && obj && obj->sop_class_uid == "1.2.840.10008.1.3.10")
        return brickfmt::unsupported("'" + f.path + "' is a DICOMDIR (an index of files): give its directory instead");
      if (f.named && files.size() == 1)
        return brickfmt::unsupported(
            "'" + f.path + "': a DICOM object without image pixel data (" +
            (obj && !obj->sop_class_uid.empty() ? "SOP Class " + obj->sop_class_uid : "no Pixel Data") + ")");
      continue;
    }
    objects.push_back(std::move(*obj));
  }
  if (objects.empty())
    return brickfmt::corrupt(where + "no DICOM image files among " + std::to_string(files.size()) + " file(s) (" +
                             std::to_string(not_dicom) + " not DICOM, " + std::to_string(no_pixels) +
                             " DICOM without pixel data, " + std::to_string(malformed.size()) + " malformed" +
                             (malformed.empty() ? std::string() : ": " + malformed.front()) + ")");

  std::vector<std::string> warnings;
  for (std::size_t i = 0; i < malformed.size() && i < 8; ++i)
    warnings.push_back("skipped a damaged or unsupported file: " + malformed[i]);
  if (malformed.size() > 8)
    warnings.push_back("skipped " + std::to_string(malformed.size() - 8) + " more damaged or unsupported files");
  if (not_dicom + no_pixels > 0)
    warnings.push_back("skipped " + std::to_string(not_dicom + no_pixels) + " of " + std::to_string(files.size()) +
                       " files: " + std::to_string(not_dicom) + " not DICOM, " + std::to_string(no_pixels) +
                       " DICOM without pixel data (e.g. '" + skipped_example + "')");
  const std::vector<DicomSeries> series = group_series(objects);
  BRICKFMT_ASSIGN_OR_RETURN(std::size_t chosen, select_series(series, options.series, where));
  const DicomSeries& s = series[chosen];
  std::string selection = std::to_string(chosen + 1) + " of " + std::to_string(series.size());
  if (series.size() > 1) {
    std::string list;
    for (std::size_t i = 0; i < series.size(); ++i) list += "\n  " + describe_series(series[i], i);
    selection += options.series.empty() ? " (the largest; choose another with --series)" : " (--series)";
    warnings.push_back("the input holds " + std::to_string(series.size()) + " series; converting " +
                       describe_series(s, chosen) + (options.series.empty() ? ", the largest" : "") +
                       " (choose with --series UID|N):" + list);
  }

  // A series that is no volume: say so, and which others there are.
  auto refuse = [&](const Status& st) {
    if (series.size() < 2) return st;
    std::string list;
    for (std::size_t i = 0; i < series.size(); ++i) list += "\n  " + describe_series(series[i], i);
    return Status(st.code(), st.message() + "; converting series " + describe_series(s, chosen) + " of " +
                                 std::to_string(series.size()) + " (choose another with --series UID|N):" + list);
  };
  const DicomObject& first = objects[s.objects.front()];
  VoxelType stored = VoxelType::kU8;
  for (std::size_t i : s.objects) {
    if (Status st = check_pixel_format(objects[i], stored); !st) return refuse(st);
  }
  if (Status st = check_series_consistency(objects, s); !st) return refuse(st);
  if (s.frames > kMaxAxisExtent)
    return brickfmt::unsupported(where + std::to_string(s.frames) + " slices exceed the limit " +
                                 std::to_string(kMaxAxisExtent));
  auto ordered = order_slices(objects, s);
  if (!ordered) return refuse(ordered.status());
  SliceStack stack = std::move(*ordered);
  for (std::size_t i : s.objects) warnings.insert(warnings.end(), objects[i].notes.begin(), objects[i].notes.end());
  warnings.insert(warnings.end(), stack.warnings.begin(), stack.warnings.end());

  std::vector<double> slopes, intercepts;
  for (const SliceRef& r : stack.slices) {
    slopes.push_back(objects[r.object].slopes[r.frame]);
    intercepts.push_back(objects[r.object].intercepts[r.frame]);
  }
  BRICKFMT_ASSIGN_OR_RETURN(RescalePlan plan,
                            plan_rescale(stored, first.bits_stored, slopes, intercepts,
                                         options.rescale && first.samples == 1, "'" + first.path + "': "));
  if (plan.varies && first.samples == 1)
    warnings.push_back(
        "Rescale Slope/Intercept differ between slices, so physical values are stored (as with "
        "--rescale): " +
        plan.note);

  brickfmt::VolumeDesc desc;
  desc.dims = {first.columns, first.rows, stack.slices.size()};
  desc.type = plan.apply ? plan.out_type : stored;
  desc.components = first.samples;
  desc.spacing = stack.spacing;
  desc.origin = stack.origin;
  BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, desc.voxel_bytes()));

  auto& md = desc.metadata;
  auto set = [&](const std::string& k, std::string v) { brickfmt::set_metadata(md, k, std::move(v)); };
  set("source_format", "dicom");
  std::string named = path;  // a directory's name, without the trailing '/'
  while (named.size() > 1 && named.back() == '/') named.pop_back();
  set("source_file", base_name(named));
  const DicomObject& z0 = objects[stack.slices.front().object];  // the first slice's object speaks for the series
  for (const auto& kv : z0.attributes) set(kv.first, kv.second);
  set("dicom.transfer_syntax", z0.transfer_syntax_name);
  set("dicom.series_selected", selection);
  set("dicom.slices", std::to_string(stack.slices.size()));
  set("dicom.files", std::to_string(s.objects.size()));
  if (stored != VoxelType::kU8 && stored != VoxelType::kI8)
    set("original_byte_order", z0.native ? (z0.big_endian ? "big" : "little") : "little");
  set("spatial_units", "mm");
  set("space", "LPS");
  if (stack.has_orientation) set("direction", format_direction(stack.axes));
  set("slice_spacing_source", stack.spacing_source);
  if (!stack.gaps.empty()) set("slice_spacing_warning", stack.gaps);
  const double slope0 = slopes.front(), intercept0 = intercepts.front();
  set("dicom.RescaleSlope", format_double(slope0));
  set("dicom.RescaleIntercept", format_double(intercept0));
  if (!z0.rescale_type.empty()) set("dicom.RescaleType", z0.rescale_type);
  std::string units = z0.rescale_type;
  if (units.empty() || units == "US") units = z0.modality == "CT" ? "HU" : "";
  if (z0.modality == "RTDOSE") {
    const std::string* du = brickfmt::find_metadata(z0.attributes, "dicom.DoseUnits");
    units = du ? (*du == "GY" ? "Gy" : *du) : units;
  }
  if (plan.apply) {
    set("rescale_applied", "stored x slope + intercept, per slice" +
                               std::string(plan.varies ? " (they differ between slices)" : "") + "; stored as " +
                               plan.note);
    if (!units.empty()) set("units", units);
  } else if (first.samples == 1 && !(slope0 == 1 && intercept0 == 0)) {
    set("rescale_slope", format_double(slope0));
    set("rescale_intercept", format_double(intercept0));
    if (!units.empty()) set("units", units);
  }
  if (first.photometric == "PALETTE COLOR")
    warnings.push_back("'" + first.path +
                       "': PALETTE COLOR: the palette indices are stored; the palette is not applied");
  if (z0.lossy) {
    set("lossy_compression", "yes: the source pixel data were compressed lossily (" + z0.transfer_syntax_name + ")");
    warnings.push_back("the source pixel data were compressed lossily (" + z0.transfer_syntax_name +
                       "): the values are the decoded ones, not the original acquisition's");
  }
  if (files.size() == 1 && first.frames == 1 && options.more_inputs.empty())
    warnings.push_back("'" + path + "' is a single slice; to convert its whole series, give its directory");
  sanitize_geometry(desc);
  BRICKFMT_RETURN_IF_ERROR(apply_header_options(path, options, desc));
  return std::unique_ptr<VolumeInput>(
      new DicomInput(std::move(desc), std::move(objects), std::move(stack.slices), stored, plan, std::move(warnings)));
}

}  // namespace brickconv
