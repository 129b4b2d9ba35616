// Stacks of 2-D images read through OpenImageIO (oiio_source.hpp), one image per z slice:
//   * a directory: every image file in it (by extension; other files are
//     skipped, with a warning);
//   * a glob pattern ("slices/img_*.tif", quoted so the shell leaves it);
//   * several files (positional inputs, ImportOptions::more_inputs);
//   * one file: every page (subimage) of a multi-page TIFF is a slice.
// Files are sorted by the natural order of the numbers in their names (s2 before
// s10); each file gives all its pages. Every slice must have the first one's
// width, height, channel count (1..4) and type, else the first one that
// differs is named. Types: 8/16/32/64-bit integers and float32/float64 as
// stored; half floats are widened to float32. Image row 0 (the top) is y = 0.
//
// Spacing: ImageJ TIFFs (ImageDescription "ImageJ=...") give x and y from
// their resolution and z from "spacing="; otherwise 1, or --spacing.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "data_source.hpp"
#include "described_input.hpp"
#include "imagestack_files.hpp"
#include "importer_common.hpp"
#include "importers.hpp"
#include "oiio_source.hpp"
#include "tiff_directories.hpp"

namespace brickconv {
namespace {

using brickfmt::Status;
using brickfmt::VoxelType;
using namespace detail;

constexpr int kMaxPages = 1 << 20;

// OpenImageIO's pixel types and the voxel types they are stored as (half
// floats are widened to float32 on reading; never written as half).
constexpr std::pair<OIIO::TypeDesc::BASETYPE, VoxelType> kTypes[] = {
    {OIIO::TypeDesc::UINT8, VoxelType::kU8},   {OIIO::TypeDesc::INT8, VoxelType::kI8},
    {OIIO::TypeDesc::UINT16, VoxelType::kU16}, {OIIO::TypeDesc::INT16, VoxelType::kI16},
    {OIIO::TypeDesc::UINT32, VoxelType::kU32}, {OIIO::TypeDesc::INT32, VoxelType::kI32},
    {OIIO::TypeDesc::UINT64, VoxelType::kU64}, {OIIO::TypeDesc::INT64, VoxelType::kI64},
    {OIIO::TypeDesc::FLOAT, VoxelType::kF32},  {OIIO::TypeDesc::DOUBLE, VoxelType::kF64},
    {OIIO::TypeDesc::HALF, VoxelType::kF32}};

std::optional<VoxelType> map_type(OIIO::TypeDesc t) {
  for (const auto& [base, type] : kTypes) {
    if (t.basetype == base) return type;
  }
  return std::nullopt;
}

OIIO::TypeDesc oiio_type(VoxelType t) {
  for (const auto& [base, type] : kTypes) {
    if (type == t) return base;  // the first match: FLOAT before HALF
  }
  return OIIO::TypeDesc::UNKNOWN;
}

// What every slice must share.
struct SliceShape {
  int width = 0, height = 0, channels = 0;
  std::string type;  // OIIO's type name of the stored data

  bool operator==(const SliceShape&) const = default;
  std::string text() const {
    return std::to_string(width) + "x" + std::to_string(height) + " with " + std::to_string(channels) +
           (channels == 1 ? " channel" : " channels") + " of " + type;
  }
};

SliceShape shape_of(const OIIO::ImageSpec& s) {
  std::string type = s.format.c_str();
  if (!s.channelformats.empty()) {
    type.clear();
    for (const auto& f : s.channelformats) type += (type.empty() ? "" : ",") + std::string(f.c_str());
  }
  return {s.width, s.height, s.nchannels, type};
}

// The most a strip longer than its image may take to read (beyond 4 slices' bytes).
constexpr std::uint64_t kMaxStripBytes = std::uint64_t{16} << 20;

struct Slice {
  std::uint32_t file;
  int subimage;
};

class ImageStackInput final : public DescribedInput {
 public:
  ImageStackInput(FilesPtr input, brickfmt::VolumeDesc desc, std::vector<std::string> files, std::vector<Slice> slices,
                  std::vector<std::string> warnings)
      : DescribedInput("imagestack", std::move(desc), std::move(warnings)),
        input_(std::move(input)),
        files_(std::move(files)),
        slices_(std::move(slices)) {}

  Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override {
    BRICKFMT_RETURN_IF_ERROR(check_slab_request(desc(), z0, nz, out.size()));
    const std::uint64_t slice_bytes = desc().dims[0] * desc().dims[1] * desc().voxel_bytes();
    try {
      for (std::uint64_t z = z0; z < z0 + nz; ++z) {
        BRICKFMT_RETURN_IF_ERROR(read_slice(z, out.subspan((z - z0) * slice_bytes, slice_bytes)));
      }
    } catch (const std::bad_alloc&) {
      return brickfmt::out_of_memory("image stack: out of memory reading slice");
    } catch (const std::exception& e) {
      return brickfmt::internal_error(std::string("image stack: OpenImageIO: ") + e.what());
    }
    return Status::ok();
  }

 private:
  Status read_slice(std::uint64_t z, std::span<std::byte> out) {
    const Slice& s = slices_[z];
    const std::string& path = files_[s.file];
    if (!image_.input || open_file_ != s.file) {
      image_ = OpenImage{};  // one file open at a time
      BRICKFMT_ASSIGN_OR_RETURN(image_, open_image(*input_, path));
      open_file_ = s.file;
    }
    OIIO::ImageInput* in = image_.input.get();
    // The file may have changed since open(): check the shape again before writing into out.
    if (!in->seek_subimage(s.subimage, 0))
      return brickfmt::corrupt("image '" + path + "': page " + std::to_string(s.subimage) + ": " + oiio_error(in));
    const OIIO::ImageSpec& spec = in->spec();
    if (static_cast<std::uint64_t>(spec.width) != desc().dims[0] ||
        static_cast<std::uint64_t>(spec.height) != desc().dims[1] || spec.depth != 1 ||
        static_cast<std::uint32_t>(spec.nchannels) != desc().components)
      return brickfmt::corrupt("image '" + path + "' changed while it was being read (now " + shape_of(spec).text() +
                               ")");
    // OpenImageIO 2.4 reads a TIFF in whole strips of RowsPerStrip rows, and allocates that
    // many rows even where the image has fewer (TIFF allows any number above the height).
    const std::uint64_t strip_rows =
        static_cast<std::uint64_t>(std::max(0, spec.get_int_attribute("tiff:RowsPerStrip", 0)));
    const std::uint64_t strip_bytes = strip_rows * spec.scanline_bytes(/*native=*/true);
    if (spec.tile_width == 0 && strip_rows > static_cast<std::uint64_t>(spec.height) &&
        strip_bytes > std::max<std::uint64_t>(4 * out.size(), kMaxStripBytes))
      return brickfmt::unsupported("image '" + path + "' (slice " + std::to_string(z) + "): strips of " +
                                   std::to_string(strip_rows) + " rows (RowsPerStrip) in an image of " +
                                   std::to_string(spec.height) + " would take " + std::to_string(strip_bytes) +
                                   " bytes to read");
    // Read as stored (TypeUnknown), converted here where the types differ: asked for a type,
    // even the stored one, OpenImageIO 2.4 converts through a buffer of 64 MiB a call, or of
    // RowsPerStrip scanlines (a number from the file) where that is more.
    const OIIO::TypeDesc want = oiio_type(desc().type);
    const bool as_stored = spec.channelformats.empty() && spec.format == want;
    if (!as_stored) stored_.resize(spec.image_bytes(/*native=*/true));
    if (!in->read_image(s.subimage, 0, 0, spec.nchannels, OIIO::TypeUnknown, as_stored ? out.data() : stored_.data()) ||
        (!as_stored && !convert_pixels(spec, stored_.data(), want, out.data())))
      return brickfmt::corrupt("image '" + path + "' (slice " + std::to_string(z) + "): " + oiio_error(in));
    return Status::ok();
  }

  // Pixels as stored (channels of spec.format, or each of its channelformats) into
  // `want`, channels interleaved.
  static bool convert_pixels(const OIIO::ImageSpec& spec, const std::byte* src, OIIO::TypeDesc want, std::byte* dst) {
    const auto src_pixel = static_cast<OIIO::stride_t>(spec.pixel_bytes(/*native=*/true));
    const auto dst_pixel = static_cast<OIIO::stride_t>(want.size() * spec.nchannels);
    std::size_t at = 0;
    for (int c = 0; c < spec.nchannels; ++c) {
      const OIIO::TypeDesc from = spec.channelformat(c);
      if (!OIIO::convert_image(1, spec.width, spec.height, 1, src + at, from, src_pixel, src_pixel * spec.width,
                               OIIO::AutoStride, dst + c * want.size(), want, dst_pixel, dst_pixel * spec.width,
                               OIIO::AutoStride))
        return false;
      at += from.size();
    }
    return true;
  }

  FilesPtr input_;
  std::vector<std::string> files_;
  std::vector<Slice> slices_;
  OpenImage image_;
  std::uint32_t open_file_ = 0;
  std::vector<std::byte> stored_;  // a slice as stored, where it is converted
};

// ImageJ's TIFF description: "ImageJ=1.x\nimages=..\nspacing=2.5\nunit=micron\n".
void apply_imagej_geometry(const OIIO::ImageSpec& spec, brickfmt::VolumeDesc& desc) {
  const std::string d = spec.get_string_attribute("ImageDescription");
  if (d.rfind("ImageJ=", 0) != 0) return;
  std::optional<double> z;
  std::string unit;
  for (auto line : split_lines(d)) {
    const auto eq = line.find('=');
    if (eq == std::string_view::npos) continue;
    const auto key = trim(line.substr(0, eq));
    const auto value = trim(line.substr(eq + 1));
    if (key == "spacing") z = parse_double(value);
    if (key == "unit") unit = std::string(value);
  }
  const float xr = spec.get_float_attribute("XResolution", 0.0f), yr = spec.get_float_attribute("YResolution", 0.0f);
  if (xr > 0 && yr > 0 && std::isfinite(xr) && std::isfinite(yr)) {
    desc.spacing[0] = 1.0 / xr;
    desc.spacing[1] = 1.0 / yr;
  }
  if (z && *z > 0) desc.spacing[2] = *z;
  brickfmt::set_metadata(desc.metadata, "spacing_source", "ImageJ description and TIFF resolution");
  const std::string u = to_lower(unit);
  if (u == "micron" || u == "um" || u == "\xc2\xb5m" || u == "\\u00b5m")
    brickfmt::set_metadata(desc.metadata, "spatial_units", "um");
  if (u == "mm") brickfmt::set_metadata(desc.metadata, "spatial_units", "mm");
  if (!unit.empty()) brickfmt::set_metadata(desc.metadata, "image.imagej_unit", unit);
}

// --- opening ------------------------------------------------------------------------

// Every page of every file, checked against the first before anything is sized.
struct StackScan {
  std::vector<Slice> slices;
  SliceShape first;
  OIIO::ImageSpec first_spec;
  std::string first_where, format;
  std::uint64_t pages_total = 0;
  bool multi_page = false;
};

// The first slice must be an image the importer reads: 2-D, 1..4 channels, a known type.
Status check_first_slice(const std::string& where, const OIIO::ImageSpec& spec, const SliceShape& shape) {
  if (spec.width < 1 || spec.height < 1)
    return brickfmt::corrupt("image " + where + " has size " + std::to_string(spec.width) + "x" +
                             std::to_string(spec.height));
  if (spec.nchannels < 1 || spec.nchannels > 4)
    return brickfmt::unsupported("image " + where + " has " + std::to_string(spec.nchannels) +
                                 " channels; 1 to 4 are supported");
  if (!map_type(spec.format))
    return brickfmt::unsupported("image " + where + ": pixel type " + shape.type + " is not supported");
  return Status::ok();
}

// One file's pages, each a slice of the first slice's shape.
Status scan_pages(const std::string& path, const std::string& file, std::uint32_t index, OIIO::ImageInput& in,
                  StackScan& scan) {
  int pages = 0;
  for (;; ++pages) {
    if (pages >= kMaxPages) return brickfmt::unsupported("image '" + file + "' has more than 2^20 pages");
    if (pages > 0 && !in.seek_subimage(pages, 0)) {
      (void)in.geterror();
      break;
    }
    const OIIO::ImageSpec& spec = in.spec();
    const std::string where = "'" + file + "'" + (pages > 0 ? " page " + std::to_string(pages) : "");
    if (spec.depth != 1)
      return brickfmt::unsupported("image " + where + " is a 3-D image (depth " + std::to_string(spec.depth) +
                                   "); only 2-D slices are supported");
    if (spec.deep) return brickfmt::unsupported("image " + where + " is a deep image; not supported");
    const SliceShape shape = shape_of(spec);
    if (scan.slices.empty()) {
      BRICKFMT_RETURN_IF_ERROR(check_first_slice(where, spec, shape));
      scan.first = shape;
      scan.first_spec = spec;
      scan.first_where = where;
      scan.format = in.format_name();
    } else if (!(shape == scan.first)) {
      return brickfmt::invalid_argument("image " + where + " is " + shape.text() + ", but the first slice " +
                                        scan.first_where + " is " + scan.first.text() +
                                        ": all slices must share size, channels and type");
    }
    scan.slices.push_back({index, pages});
    if (scan.slices.size() > brickfmt::kMaxAxisExtent)
      return brickfmt::unsupported("'" + path + "': more than 2^40 slices");
  }
  scan.pages_total += static_cast<std::uint64_t>(pages);
  scan.multi_page |= pages > 1;
  return Status::ok();
}

// A TIFF's pages are all there: OpenImageIO reads as many as its directory chain holds.
Status check_tiff_pages(const InputFiles& files, const std::string& file, std::uint64_t pages_read) {
  BRICKFMT_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> source, files.open(file));
  BRICKFMT_ASSIGN_OR_RETURN(const std::uint64_t directories, count_tiff_directories(*source));
  if (directories != pages_read)
    return brickfmt::corrupt("image '" + file + "': OpenImageIO read " + std::to_string(pages_read) +
                             " page(s) of the " + std::to_string(directories) + " its directory chain holds");
  return Status::ok();
}

brickfmt::Result<StackScan> scan_stack(const InputFiles& files, const std::string& path, const FileList& list) {
  StackScan scan;
  for (std::size_t f = 0; f < list.files.size(); ++f) {
    BRICKFMT_ASSIGN_OR_RETURN(OpenImage image, open_image(files, list.files[f]));
    const std::uint64_t before = scan.pages_total;
    BRICKFMT_RETURN_IF_ERROR(scan_pages(path, list.files[f], static_cast<std::uint32_t>(f), *image.input, scan));
    if (std::string_view(image.input->format_name()) == "tiff")
      BRICKFMT_RETURN_IF_ERROR(check_tiff_pages(files, list.files[f], scan.pages_total - before));
  }
  return scan;
}

// What the stack is: its files, pages, type and channels, and the first image's attributes.
void record_stack(const InputFiles& files, const std::string& path, const FileList& list, const StackScan& scan,
                  brickfmt::VolumeDesc& desc) {
  auto set = [&](const std::string& k, std::string v) { brickfmt::set_metadata(desc.metadata, k, std::move(v)); };
  const OIIO::ImageSpec& spec = scan.first_spec;
  set("source_format", "imagestack");
  set("source_file", base_name(path));
  set("image.format", scan.format);
  set("image.stack", list.kind);
  set("image.files", std::to_string(list.files.size()));
  if (scan.multi_page) set("image.pages", std::to_string(scan.pages_total));
  set("image.type", scan.first.type);
  std::string channels;
  for (const auto& c : spec.channelnames) channels += (channels.empty() ? "" : ",") + c;
  if (!channels.empty()) set("image.channels", channels);
  if (const int bits = spec.get_int_attribute("oiio:BitsPerSample", 0); bits > 0)
    set("image.bits_per_sample", std::to_string(bits));
  if (const int o = spec.get_int_attribute("Orientation", 1); o != 1) set("image.orientation", std::to_string(o));
  set("image.axes", "x = columns, y = rows from the top, z = slices in natural file-name order");
  if (brickfmt::voxel_type_size(desc.type) > 1) {
    auto source = files.open(list.files[0]);
    auto head = source ? read_head(**source, 8) : brickfmt::Result<std::string>(source.status());
    if (head && head->size() >= 2) {
      if (head->rfind("II", 0) == 0) set("original_byte_order", "little");
      if (head->rfind("MM", 0) == 0 || head->rfind("\x89PNG", 0) == 0) set("original_byte_order", "big");
    }
  }
  for (const auto& p : spec.extra_attribs) {
    const OIIO::TypeDesc t = p.type();
    if (p.nvalues() > 16 || t.arraylen > 16) continue;  // ICC profiles, EXIF blobs, thumbnails
    if (t.basetype == OIIO::TypeDesc::STRING || t.basetype == OIIO::TypeDesc::FLOAT ||
        t.basetype == OIIO::TypeDesc::INT || t.basetype == OIIO::TypeDesc::UINT ||
        t.basetype == OIIO::TypeDesc::DOUBLE || t.basetype == OIIO::TypeDesc::INT16 ||
        t.basetype == OIIO::TypeDesc::UINT16)
      set("image.attr." + p.name().string(), clip_text(p.get_string(16)));
  }
}

std::vector<std::string> stack_warnings(const std::string& path, const FileList& list, const StackScan& scan) {
  std::vector<std::string> warnings;
  if (!list.skipped.empty()) {
    std::string names;
    for (std::size_t i = 0; i < list.skipped.size() && i < 3; ++i) names += (i ? ", " : "") + list.skipped[i];
    warnings.push_back("directory '" + path + "': skipped " + std::to_string(list.skipped.size()) +
                       " file(s) that are not images (" + names + (list.skipped.size() > 3 ? ", ..." : "") + ")");
  }
  if (scan.first_spec.format.basetype == OIIO::TypeDesc::HALF || !scan.first_spec.channelformats.empty())
    warnings.push_back("image stack '" + path + "': " + scan.first.type + " pixels are stored as float32");
  return warnings;
}

}  // namespace

bool probe_imagestack(const InputFiles& files, const std::string& path, std::span<const std::byte> head) {
  if (head.empty()) {
    // The registry asks before reading a head: a directory or a pattern.
    const EntryKind kind = files.kind(path);
    if (kind == EntryKind::kDirectory) {
      auto entries = files.list(path, /*recursive=*/false, 100000);
      return entries && std::any_of(entries->begin(), entries->end(),
                                    [](const std::string& e) { return has_image_extension(base_name(e)); });
    }
    if (has_glob_chars(path) && kind == EntryKind::kMissing) return true;
    return has_image_extension(path);
  }
  if (has_image_extension(path)) return true;
  const std::string_view h(reinterpret_cast<const char*>(head.data()), std::min<std::size_t>(head.size(), 16));
  return !plugin_for("", h).empty();
}

OpenResult open_imagestack(const FilesPtr& files, const std::string& path, const ImportOptions& options) {
  BRICKFMT_ASSIGN_OR_RETURN(FileList list, list_files(*files, path, options));
  BRICKFMT_ASSIGN_OR_RETURN(StackScan scan, scan_stack(*files, path, list));
  brickfmt::VolumeDesc desc;
  desc.type = *map_type(scan.first_spec.format);
  if (!scan.first_spec.channelformats.empty()) desc.type = VoxelType::kF32;  // mixed channel types: read as float
  desc.components = static_cast<std::uint32_t>(scan.first.channels);
  desc.dims = {static_cast<std::uint64_t>(scan.first.width), static_cast<std::uint64_t>(scan.first.height),
               scan.slices.size()};
  BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, desc.voxel_bytes()));
  std::vector<std::string> warnings = stack_warnings(path, list, scan);
  record_stack(*files, path, list, scan, desc);
  apply_imagej_geometry(scan.first_spec, desc);
  sanitize_geometry(desc);
  BRICKFMT_RETURN_IF_ERROR(apply_header_options(path, options, desc));
  return std::unique_ptr<VolumeInput>(
      new ImageStackInput(files, std::move(desc), std::move(list.files), std::move(scan.slices), std::move(warnings)));
}

}  // namespace brickconv
