// The DICOM importer's pieces (dicom_importer.cpp is the plugin):
//   dicom_files.cpp   finds the files of the input and reads their headers;
//   dicom_input.cpp   the VolumeInput: one frame per z, decoded and rescaled;
//   dicom_header.cpp  reads one file's header through GDCM into a DicomObject
//                     (dicom_geometry.cpp: its positions, orientation, rescale);
//   dicom_structure.cpp checks a file is well-formed before GDCM reads it;
//   dicom_codecs.cpp  decodes RLE and checks JPEG/JPEG-LS/JPEG 2000 frame headers;
//   dicom_series.cpp  groups objects into series, picks one, orders its slices
//                     along the slice normal and plans the value rescale.
// Only dicom_header.cpp, dicom_geometry.cpp, dicom_input.cpp and
// dicom_structure.cpp (for the dictionary) include GDCM. Every byte is read
// through the byte-source seam (GDCM through a std::istream over a
// ByteSource), so a series can be read from memory.
//
//   BRICKFMT_ASSIGN_OR_RETURN(auto obj, read_dicom_header(*files, path, /*named=*/true, &seen));
//   auto series = group_series(objects);
//   BRICKFMT_ASSIGN_OR_RETURN(SliceStack stack, order_slices(objects, series[i]));
#pragma once

#include <array>
#include <cstdint>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"
#include "byte_source.hpp"
#include "volume_input.hpp"

namespace brickconv::detail {

using Vec6d = std::array<double, 6>;

// One DICOM object (usually one file = one slice; multi-frame objects hold many)
// as its header describes it. Filled by read_dicom_header; nothing sized from
// it is allocated before open_dicom has checked it.
struct DicomObject {
  std::string path;
  std::string series_uid, sop_instance_uid, sop_class_uid, modality;
  std::string transfer_syntax;       // UID
  std::string transfer_syntax_name;  // as GDCM names it
  bool transfer_syntax_lossy = false;
  bool decodable = false;  // one of GDCM's codecs reads this transfer syntax
  std::optional<std::int64_t> series_number, instance_number;

  std::uint32_t rows = 0, columns = 0, samples = 1;
  std::uint32_t bits_allocated = 0, bits_stored = 0, high_bit = 0, planar = 0;
  bool is_signed = false;
  std::string photometric;
  std::uint64_t frames = 1;

  // Geometry, per frame (enhanced multi-frame objects carry one per frame).
  std::vector<std::optional<std::array<double, 3>>> positions;
  std::vector<std::optional<Vec6d>> orientations;
  std::string position_source;                         // which attribute the positions came from
  std::optional<std::array<double, 2>> pixel_spacing;  // (row spacing = y, column spacing = x)
  std::string pixel_spacing_source;
  std::optional<double> slice_thickness, spacing_between_slices;
  // Value rescale per frame (1 and 0 when absent).
  std::vector<double> slopes, intercepts;
  std::string rescale_type;  // e.g. "HU"

  // Pixel Data. Native (uncompressed) data are read directly at value_offset.
  bool has_pixel_data = false;
  bool native = false, big_endian = false;
  std::uint64_t value_offset = 0, value_length = 0;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> fragments;  // encapsulated: (offset, length) of each
  bool rle = false;    // RLE Lossless: decoded by decode_rle_frame, not GDCM
  std::string defect;  // why the pixel data cannot be read ("" = none)
  bool lossy = false;  // Lossy Image Compression "01" or a lossy transfer syntax

  // "dicom.<Keyword>" → value, technical and identifying alike (the converter's
  // privacy filter withholds the latter without --keep-phi).
  brickfmt::Metadata attributes;
  std::vector<std::string> notes;  // per-object warnings (e.g. frames without positions)

  std::uint64_t frame_bytes() const { return std::uint64_t{rows} * columns * samples * (bits_allocated / 8); }
};

// GDCM reports through process-wide trace streams and promises no thread
// safety: every use of GDCM holds this guard, which also collects what GDCM
// said so that errors can quote it.
class GdcmGuard {
 public:
  GdcmGuard();
  ~GdcmGuard();
  GdcmGuard(const GdcmGuard&) = delete;
  GdcmGuard& operator=(const GdcmGuard&) = delete;
  // GDCM's messages since the guard was taken, as one line ("" when none).
  std::string messages() const;

 private:
  std::unique_lock<std::mutex> lock_;
};

// What a file says it is, as far as it could be read: a damaged file's
// series is known when the damage lies after Series Instance UID.
struct DicomIdentity {
  std::string media_storage_sop_class;  // (0002,0002)
  std::string series_uid;               // (0020,000E), top level
};

// Where a file's Pixel Data lie, found by walking the whole file's structure.
struct DicomLayout {
  std::string transfer_syntax;          // (0002,0010)
  std::string media_storage_sop_class;  // (0002,0002)
  bool has_pixel_data = false;
  bool encapsulated = false;  // compressed: fragments follow
  bool truncated = false;     // the Pixel Data run past the end of the file
  std::uint64_t pixel_value_offset = 0, pixel_value_length = 0;
  // Encapsulated: each fragment's data (offset, length) after the Basic Offset Table.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> fragments;
  // Zero bytes after the last element, ignored as GDCM, DCMTK and pydicom do
  // (scanners pad files; one GE MR series carries 2.5 MB of them).
  std::uint64_t trailing_zero_bytes = 0;
};

// Checks that `file` is a well-formed DICOM Part 10 file (preamble, File Meta
// Information, every element, sequence, item and fragment inside its container
// and the file) without GDCM, which aborts on many malformed files. A Pixel
// Data element cut short by the end of the file is reported, not an error;
// zero bytes after the last top-level element are padding. `seen` (optional)
// receives what the file says it is, also when it is malformed.
// Errors: kCorrupt naming the byte, kUnsupported (deflated transfer syntax).
brickfmt::Result<DicomLayout> check_dicom_structure(const ByteSource& file, DicomIdentity* seen = nullptr);

// Reads the header (everything before Pixel Data) of one file. Returns nullopt
// for files that are not DICOM, unless `named` (the user named this file):
// then that is an error too. `seen` (optional) receives what the file says it
// is, as far as it could be read. Errors: kIo, kCorrupt (a DICOM file whose
// header cannot be read), kUnsupported.
brickfmt::Result<std::optional<DicomObject>> read_dicom_header(const InputFiles& files, const std::string& path,
                                                               bool named, DicomIdentity* seen = nullptr);

// Decodes one RLE Lossless frame (PS3.5 Annex G) into `out`: `pixels` pixels
// of `samples` interleaved samples, each `bytes_per_sample` little-endian bytes.
// Errors: kCorrupt (a header, segment or run that does not fit).
brickfmt::Status decode_rle_frame(std::span<const std::byte> fragment, std::uint32_t samples,
                                  std::uint32_t bytes_per_sample, std::uint64_t pixels, std::span<std::byte> out,
                                  const std::string& where);

// Checks the first bytes of a compressed frame (JPEG SOF, JPEG-LS SOF55,
// JPEG 2000 SIZ) against the DICOM header before GDCM decodes it: GDCM writes
// past its buffer when they disagree. Other transfer syntaxes pass.
// Errors: kCorrupt.
brickfmt::Status check_codestream_header(std::span<const std::byte> head, const std::string& transfer_syntax,
                                         std::uint32_t columns, std::uint32_t rows, std::uint32_t samples,
                                         std::uint32_t bits_allocated, const std::string& where);

// The files of the input: a directory (searched recursively), a file, or a
// list of files and directories (ImportOptions::more_inputs).
struct InputFile {
  std::string path;
  bool named;  // given by the user, not found in a directory
};
brickfmt::Result<std::vector<InputFile>> collect_files(const InputFiles& files, const std::string& path,
                                                       const ImportOptions& options);

// A DICOM file that could not be read: why, and what it said it was.
struct DamagedFile {
  std::string path, why;
  DicomIdentity identity;
};
// Every file's header: the image objects, and what was skipped.
struct ScannedFiles {
  std::vector<DicomObject> objects;
  std::vector<DamagedFile> damaged;  // DICOM files (magic or .dcm name) found in a directory, unreadable
  std::size_t not_dicom = 0, no_pixels = 0;
  std::string skipped_example;  // a file that is not DICOM, or has no pixel data
};
// Reads every file's header. A named file that cannot be read is an error;
// one found in a directory is listed as damaged. Errors: kIo, kCorrupt, kUnsupported.
brickfmt::Result<ScannedFiles> scan_files(const InputFiles& files, const std::vector<InputFile>& inputs);

// One series: the objects sharing a Series Instance UID.
struct DicomSeries {
  std::string uid;
  std::optional<std::int64_t> number;
  std::string modality;
  std::vector<std::size_t> objects;  // indices into the object list, in file order
  std::uint64_t frames = 0;
  std::uint32_t rows = 0, columns = 0;
  std::uint64_t voxels() const { return frames * rows * columns; }
};

// Groups image objects by Series Instance UID; the list is ordered by Series
// Number, then UID (the order --series N counts in).
std::vector<DicomSeries> group_series(const std::vector<DicomObject>& objects);
// "#2: series number 5, CT, 512x512, 120 slices, UID 1.2.3" (N counts from 1).
std::string describe_series(const DicomSeries& s, std::size_t index);
// Picks the series named by `choice` (a UID or N), or the largest when empty.
// Errors: kInvalidArgument (no such series), listing those there are.
brickfmt::Result<std::size_t> select_series(const std::vector<DicomSeries>& series, const std::string& choice,
                                            const std::string& where);

// Every object of the series has the same pixel layout and orientation as the
// first, and readable pixel data. Errors: kCorrupt naming both files.
brickfmt::Status check_series_consistency(const std::vector<DicomObject>& objects, const DicomSeries& s);

// One slice of the volume: frame `frame` of object `object`.
struct SliceRef {
  std::size_t object = 0;
  std::uint64_t frame = 0;
};

// The slices in z order and the grid they lie on.
struct SliceStack {
  std::vector<SliceRef> slices;
  brickfmt::Vec3d spacing{1, 1, 1};
  brickfmt::Vec3d origin{0, 0, 0};
  std::array<std::array<double, 3>, 3> axes{};  // unit direction of x, y, z in patient space (LPS)
  bool has_orientation = false;
  std::string spacing_source;  // how spacing z was found
  std::vector<std::string> warnings;
  std::string gaps;                  // the uneven steps found, for the metadata ("" = even)
  std::uint64_t missing_slices = 0;  // slices the gaps that are whole multiples of the step leave out
};

// Orders the series' frames by Image Position (Patient) projected on the slice
// normal (never by file name or Instance Number), and derives spacing, origin
// (the first slice's position) and directions. Uneven or missing slices give
// a warning listing the gaps; a gap of about a whole number (2 or more) of
// steps counts the slices it leaves out in missing_slices. Errors: kCorrupt (no position in a series of
// several slices, two slices at one position, orientation not orthonormal).
brickfmt::Result<SliceStack> order_slices(const std::vector<DicomObject>& objects, const DicomSeries& s);

// How stored values become physical ones (stored × slope + intercept).
struct RescalePlan {
  bool apply = false;  // convert while reading
  brickfmt::VoxelType out_type = brickfmt::VoxelType::kU8;
  std::string note;     // why this type, for the metadata
  bool varies = false;  // slopes or intercepts differ between slices
};

// Plans the rescale of stored values of `stored` type (bits_stored significant
// bits) under the given per-slice slopes and intercepts: applied when `requested`
// or when they vary between slices; the output type is the smallest that holds
// every possible physical value exactly (integers), else float32 when it keeps
// every stored value recoverable, else float64. Errors: kCorrupt (a slope of 0,
// non-finite values).
brickfmt::Result<RescalePlan> plan_rescale(brickfmt::VoxelType stored, std::uint32_t bits_stored,
                                           const std::vector<double>& slopes, const std::vector<double>& intercepts,
                                           bool requested, const std::string& where);

}  // namespace brickconv::detail
