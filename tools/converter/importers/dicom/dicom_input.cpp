#include "dicom_input.hpp"

#include <gdcmDataElement.h>
#include <gdcmFragment.h>
#include <gdcmJPEG2000Codec.h>
#include <gdcmJPEGCodec.h>
#include <gdcmJPEGLSCodec.h>
#include <gdcmPhotometricInterpretation.h>
#include <gdcmSequenceOfFragments.h>
#include <gdcmTransferSyntax.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <type_traits>

#include "brickfmt/voxel_dispatch.hpp"
#include "described_input.hpp"
#include "importer_common.hpp"

namespace brickconv::detail {
namespace {

using brickfmt::Status;
using brickfmt::VoxelType;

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

class DicomInput final : public DescribedInput {
 public:
  DicomInput(FilesPtr files, brickfmt::VolumeDesc desc, std::vector<DicomObject> objects, std::vector<SliceRef> slices,
             VoxelType stored, RescalePlan plan, std::vector<std::string> warnings)
      : DescribedInput("dicom", std::move(desc), std::move(warnings)),
        files_(std::move(files)),
        objects_(std::move(objects)),
        slices_(std::move(slices)),
        stored_(stored),
        plan_(plan) {}

  Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override {
    BRICKFMT_RETURN_IF_ERROR(check_slab_request(desc(), z0, nz, out.size()));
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
          brickfmt::visit_voxel_type(stored_, [&](auto in) {
            brickfmt::visit_voxel_type(plan_.out_type, [&](auto outv) {
              rescale_values<decltype(in), decltype(outv)>(stored, dst, slope, intercept);
            });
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
  // The file of object `object` (kept open while consecutive slices come from it).
  Status open_file(std::size_t object) {
    if (open_object_ == object) return Status::ok();
    open_object_ = kNone;
    BRICKFMT_ASSIGN_OR_RETURN(file_, files_->open(objects_[object].path));
    open_object_ = object;
    return Status::ok();
  }

  // One frame's stored values: native byte order, samples interleaved, significant bits only.
  Status read_frame(const SliceRef& s, std::span<std::byte> dst) {
    const DicomObject& o = objects_[s.object];
    if (o.native) {
      BRICKFMT_RETURN_IF_ERROR(open_file(s.object));
      BRICKFMT_RETURN_IF_ERROR(file_->read_exact(o.value_offset + s.frame * o.frame_bytes(), dst)
                                   .with_context("reading " + frame_name(o, s.frame) + ": "));
      if (o.big_endian && o.bits_allocated > 8) swap_bytes(dst, o.bits_allocated / 8);
      if (o.samples > 1 && o.planar == 1) interleave_planes(dst, o.samples, o.bits_allocated / 8, tmp_);
    } else if (o.rle) {
      BRICKFMT_RETURN_IF_ERROR(open_file(s.object));
      const auto [offset, length] = o.fragments[s.frame];
      fragment_.resize(length);
      BRICKFMT_RETURN_IF_ERROR(
          file_->read_exact(offset, fragment_).with_context("reading " + frame_name(o, s.frame) + ": "));
      BRICKFMT_RETURN_IF_ERROR(decode_rle_frame(fragment_, o.samples, o.bits_allocated / 8,
                                                std::uint64_t{o.rows} * o.columns, dst, frame_name(o, s.frame) + ": "));
    } else {
      BRICKFMT_RETURN_IF_ERROR(decode_frame(s, dst));
    }
    if (o.bits_stored < o.bits_allocated) {
      brickfmt::visit_voxel_type(stored_, [&](auto t) {
        using T = decltype(t);
        if constexpr (std::is_integral_v<T>) normalize_bits<T>(dst, o.bits_stored, o.high_bit, o.is_signed);
      });
    }
    return Status::ok();
  }

  // The codestream header of a frame's first fragment must describe the image
  // the DICOM header does before GDCM decodes it (GDCM overruns its buffer otherwise).
  Status read_fragments(const DicomObject& o, std::size_t object, std::uint64_t frame, const std::string& where) {
    BRICKFMT_RETURN_IF_ERROR(open_file(object));
    // A multi-frame object has one fragment per frame; a single frame may span several.
    const std::size_t first = o.frames == 1 ? 0 : static_cast<std::size_t>(frame);
    const std::size_t last = o.frames == 1 ? o.fragments.size() : first + 1;
    fragment_.clear();
    fragment_ends_.clear();
    for (std::size_t i = first; i < last; ++i) {
      const auto [offset, length] = o.fragments[i];
      const std::size_t at = fragment_.size();
      fragment_.resize(at + length);
      BRICKFMT_RETURN_IF_ERROR(file_->read_exact(offset, std::span(fragment_).subspan(at)).with_context(where));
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
  FilesPtr files_;
  std::vector<DicomObject> objects_;
  std::vector<SliceRef> slices_;
  VoxelType stored_;
  RescalePlan plan_;
  std::size_t open_object_ = kNone;  // file_ holds this object's file
  std::unique_ptr<ByteSource> file_;
  std::vector<std::byte> frame_, tmp_, fragment_;
  std::vector<std::size_t> fragment_ends_;  // where each fragment read into fragment_ ends
};

}  // namespace

std::unique_ptr<VolumeInput> make_dicom_input(FilesPtr files, brickfmt::VolumeDesc desc,
                                              std::vector<DicomObject> objects, std::vector<SliceRef> slices,
                                              VoxelType stored, RescalePlan plan, std::vector<std::string> warnings) {
  return std::make_unique<DicomInput>(std::move(files), std::move(desc), std::move(objects), std::move(slices), stored,
                                      plan, std::move(warnings));
}

}  // namespace brickconv::detail
