// Stacks of 2-D images read through OpenImageIO, one image per z slice:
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
#include <glob.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "data_source.hpp"
#include "importer_common.hpp"
#include "importers.hpp"

namespace brickconv {
namespace {

using brickfmt::Status;
using brickfmt::VoxelType;
using namespace detail;
namespace fs = std::filesystem;
using namespace std::string_view_literals;

constexpr int kMaxPages = 1 << 20;
constexpr std::size_t kMaxMetadataText = 4096;

// Extensions taken from a directory or recognised by the probe: formats OIIO
// reads that are images (not DICOM, which has its own importer, not Radiance
// .hdr, which NIfTI/Analyze also uses, not camera raw or movies).
constexpr std::array<std::string_view, 27> kImageExtensions{
    ".tif", ".tiff", ".png", ".jpg", ".jpeg", ".jpe", ".bmp", ".dib", ".gif", ".tga", ".webp", ".exr",  ".jp2", ".j2k",
    ".pgm", ".ppm",  ".pbm", ".pnm", ".pfm",  ".sgi", ".rgb", ".bw",  ".psd", ".dpx", ".cin",  ".fits", ".dds"};

bool has_image_extension(const std::string& path) {
  for (auto e : kImageExtensions) {
    if (ends_with_ci(path, e)) return true;
  }
  return false;
}

bool has_glob_chars(const std::string& s) { return s.find_first_of("*?[") != std::string::npos; }

bool is_directory(const std::string& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

bool exists(const std::string& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

// OIIO plugin for a file, by extension or by signature; "" = let OIIO search.
std::string plugin_for(const std::string& path, std::string_view head) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 27> kByExt{{
      {".tif", "tiff"},  {".tiff", "tiff"},   {".png", "png"},      {".jpg", "jpeg"},     {".jpeg", "jpeg"},
      {".jpe", "jpeg"},  {".bmp", "bmp"},     {".dib", "bmp"},      {".gif", "gif"},      {".tga", "targa"},
      {".webp", "webp"}, {".exr", "openexr"}, {".jp2", "jpeg2000"}, {".j2k", "jpeg2000"}, {".pgm", "pnm"},
      {".ppm", "pnm"},   {".pbm", "pnm"},     {".pnm", "pnm"},      {".pfm", "pnm"},      {".sgi", "sgi"},
      {".rgb", "sgi"},   {".bw", "sgi"},      {".psd", "psd"},      {".dpx", "dpx"},      {".cin", "cineon"},
      {".fits", "fits"}, {".dds", "dds"},
  }};
  for (const auto& [ext, plugin] : kByExt) {
    if (ends_with_ci(path, ext)) return std::string(plugin);
  }
  auto starts = [&](std::string_view magic) { return head.substr(0, magic.size()) == magic; };
  if (starts("II*\0"sv) || starts("MM\0*"sv) || starts("II+\0"sv) || starts("MM\0+"sv)) return "tiff";
  if (starts("\x89PNG\r\n\x1a\n"sv)) return "png";
  if (starts("\xff\xd8\xff"sv)) return "jpeg";
  if (starts("\x76\x2f\x31\x01"sv)) return "openexr";
  return "";
}

// --- natural order ---------------------------------------------------------------

// Digit runs compare as numbers (s2 < s10), other characters case-insensitively;
// ties fall back to the plain byte order so the order is total.
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])), db = std::isdigit(static_cast<unsigned char>(b[j]));
    if (da && db) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::size_t is = i, js = j;  // skip leading zeros
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
      continue;
    }
    const int ca = std::tolower(static_cast<unsigned char>(a[i])), cb = std::tolower(static_cast<unsigned char>(b[j]));
    if (ca != cb) return ca < cb;
    ++i;
    ++j;
  }
  if ((i < a.size()) != (j < b.size())) return j < b.size();
  return a < b;
}

// --- the list of files -----------------------------------------------------------

struct FileList {
  std::vector<std::string> files;
  std::vector<std::string> skipped;  // directory entries that are not images
  std::string kind;                  // "directory", "glob", "list", "file"
};

brickfmt::Result<FileList> list_files(const std::string& path, const ImportOptions& options) {
  FileList l;
  if (!options.more_inputs.empty()) {
    l.kind = "list";
    l.files.push_back(path);
    l.files.insert(l.files.end(), options.more_inputs.begin(), options.more_inputs.end());
  } else if (is_directory(path)) {
    l.kind = "directory";
    std::error_code ec;
    fs::directory_iterator it(path, ec), end;
    if (ec) return brickfmt::io_error("cannot list directory '" + path + "': " + ec.message());
    for (; it != end; it.increment(ec)) {
      if (ec) return brickfmt::io_error("cannot list directory '" + path + "': " + ec.message());
      const std::string name = it->path().filename().string();
      if (name.empty() || name[0] == '.') continue;
      std::error_code ec2;
      if (!it->is_regular_file(ec2)) continue;
      if (has_image_extension(name)) {
        l.files.push_back(it->path().string());
      } else {
        l.skipped.push_back(name);
      }
      if (l.files.size() + l.skipped.size() > kMaxDataFiles)
        return brickfmt::unsupported("directory '" + path + "' holds more than " + std::to_string(kMaxDataFiles) +
                                     " files");
    }
    if (l.files.empty())
      return brickfmt::invalid_argument("directory '" + path + "' holds no image files (.tif, .png, .jpg, ...)");
  } else if (has_glob_chars(path) && !exists(path)) {
    l.kind = "glob";
    glob_t g{};
    const int rc = ::glob(path.c_str(), 0, nullptr, &g);
    if (rc == 0) {
      for (std::size_t i = 0; i < g.gl_pathc && l.files.size() <= kMaxDataFiles; ++i) {
        std::error_code ec;
        if (fs::is_regular_file(g.gl_pathv[i], ec)) l.files.emplace_back(g.gl_pathv[i]);
      }
    }
    globfree(&g);
    if (rc == GLOB_NOSPACE) return brickfmt::out_of_memory("expanding '" + path + "': out of memory");
    if (l.files.empty()) return brickfmt::invalid_argument("no files match '" + path + "'");
  } else {
    l.kind = "file";
    l.files.push_back(path);
  }
  if (l.files.size() > kMaxDataFiles)
    return brickfmt::unsupported("'" + path + "': more than " + std::to_string(kMaxDataFiles) + " slice files");
  std::sort(l.files.begin(), l.files.end(), natural_less);
  for (std::size_t i = 1; i < l.files.size(); ++i) {
    if (l.files[i] == l.files[i - 1]) return brickfmt::invalid_argument("'" + l.files[i] + "' is given twice");
  }
  for (const auto& f : l.files) {
    std::error_code ec;
    if (!fs::exists(f, ec)) return brickfmt::io_error("cannot open '" + f + "': no such file");
    if (fs::is_directory(f, ec)) return brickfmt::invalid_argument("'" + f + "' is a directory, not an image");
  }
  return l;
}

// --- images --------------------------------------------------------------------------

std::string oiio_error(OIIO::ImageInput* in) {
  std::string e = in ? in->geterror() : OIIO::geterror();
  if (in && e.empty()) e = OIIO::geterror();
  e = std::string(trim(e));
  return e.empty() ? "unknown OpenImageIO error" : e;
}

brickfmt::Result<std::unique_ptr<OIIO::ImageInput>> open_image(const std::string& path) {
  BRICKFMT_ASSIGN_OR_RETURN(std::string head, read_file_head(path, 16));  // kIo for unreadable files
  const std::string plugin = plugin_for(path, head);
  // Values as stored: no premultiplying of colour by an unassociated alpha.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  std::unique_ptr<OIIO::ImageInput> in;
  if (plugin.empty()) {
    in = OIIO::ImageInput::open(path, &config);  // unknown name and signature: let OIIO try its readers
  } else {
    // A reader picked by name, not by trying every plugin on a file that may be damaged.
    in = OIIO::ImageInput::create(plugin, false);
    OIIO::ImageSpec spec;
    if (in && !in->open(path, spec, config)) {
      const std::string e = oiio_error(in.get());
      return brickfmt::corrupt("cannot read image '" + path + "': " + e);
    }
  }
  if (!in) return brickfmt::corrupt("cannot read image '" + path + "': " + oiio_error(nullptr));
  return in;
}

std::optional<VoxelType> map_type(OIIO::TypeDesc t) {
  switch (t.basetype) {
    case OIIO::TypeDesc::UINT8:
      return VoxelType::kU8;
    case OIIO::TypeDesc::INT8:
      return VoxelType::kI8;
    case OIIO::TypeDesc::UINT16:
      return VoxelType::kU16;
    case OIIO::TypeDesc::INT16:
      return VoxelType::kI16;
    case OIIO::TypeDesc::UINT32:
      return VoxelType::kU32;
    case OIIO::TypeDesc::INT32:
      return VoxelType::kI32;
    case OIIO::TypeDesc::UINT64:
      return VoxelType::kU64;
    case OIIO::TypeDesc::INT64:
      return VoxelType::kI64;
    case OIIO::TypeDesc::HALF:
    case OIIO::TypeDesc::FLOAT:
      return VoxelType::kF32;
    case OIIO::TypeDesc::DOUBLE:
      return VoxelType::kF64;
    default:
      return std::nullopt;
  }
}

OIIO::TypeDesc oiio_type(VoxelType t) {
  switch (t) {
    case VoxelType::kU8:
      return OIIO::TypeDesc::UINT8;
    case VoxelType::kI8:
      return OIIO::TypeDesc::INT8;
    case VoxelType::kU16:
      return OIIO::TypeDesc::UINT16;
    case VoxelType::kI16:
      return OIIO::TypeDesc::INT16;
    case VoxelType::kU32:
      return OIIO::TypeDesc::UINT32;
    case VoxelType::kI32:
      return OIIO::TypeDesc::INT32;
    case VoxelType::kU64:
      return OIIO::TypeDesc::UINT64;
    case VoxelType::kI64:
      return OIIO::TypeDesc::INT64;
    case VoxelType::kF32:
      return OIIO::TypeDesc::FLOAT;
    case VoxelType::kF64:
      return OIIO::TypeDesc::DOUBLE;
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

struct Slice {
  std::uint32_t file;
  int subimage;
};

class ImageStackInput final : public VolumeInput {
 public:
  ImageStackInput(brickfmt::VolumeDesc desc, std::vector<std::string> files, std::vector<Slice> slices,
                  std::vector<std::string> warnings)
      : desc_(std::move(desc)), files_(std::move(files)), slices_(std::move(slices)), warnings_(std::move(warnings)) {}
  std::string_view format_name() const override { return "imagestack"; }
  const brickfmt::VolumeDesc& describe() const override { return desc_; }
  std::vector<std::string> warnings() const override { return warnings_; }

  Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override {
    BRICKFMT_RETURN_IF_ERROR(check_slab_request(desc_, z0, nz, out.size()));
    const std::uint64_t slice_bytes = desc_.dims[0] * desc_.dims[1] * desc_.voxel_bytes();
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
    if (!in_ || open_file_ != s.file) {
      in_.reset();
      BRICKFMT_ASSIGN_OR_RETURN(in_, open_image(path));
      open_file_ = s.file;
    }
    // The file may have changed since open(): check the shape again before writing into out.
    if (!in_->seek_subimage(s.subimage, 0))
      return brickfmt::corrupt("image '" + path + "': page " + std::to_string(s.subimage) + ": " +
                               oiio_error(in_.get()));
    const OIIO::ImageSpec& spec = in_->spec();
    if (static_cast<std::uint64_t>(spec.width) != desc_.dims[0] ||
        static_cast<std::uint64_t>(spec.height) != desc_.dims[1] || spec.depth != 1 ||
        static_cast<std::uint32_t>(spec.nchannels) != desc_.components)
      return brickfmt::corrupt("image '" + path + "' changed while it was being read (now " + shape_of(spec).text() +
                               ")");
    if (!in_->read_image(s.subimage, 0, 0, spec.nchannels, oiio_type(desc_.type), out.data()))
      return brickfmt::corrupt("image '" + path + "' (slice " + std::to_string(z) + "): " + oiio_error(in_.get()));
    return Status::ok();
  }

  brickfmt::VolumeDesc desc_;
  std::vector<std::string> files_;
  std::vector<Slice> slices_;
  std::vector<std::string> warnings_;
  std::unique_ptr<OIIO::ImageInput> in_;
  std::uint32_t open_file_ = 0;
};

std::string clip(std::string s) {
  if (s.size() > kMaxMetadataText) s = s.substr(0, kMaxMetadataText) + "...";
  return s;
}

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

}  // namespace

bool probe_imagestack(const std::string& path, std::span<const std::byte> head) {
  if (head.empty()) {
    // The registry asks before reading a head: a directory or a pattern.
    if (is_directory(path)) {
      std::error_code ec;
      fs::directory_iterator it(path, ec), end;
      for (std::size_t n = 0; !ec && it != end && n < 100000; it.increment(ec), ++n) {
        if (has_image_extension(it->path().filename().string())) return true;
      }
      return false;
    }
    if (has_glob_chars(path) && !exists(path)) return true;
    return has_image_extension(path);
  }
  if (has_image_extension(path)) return true;
  const std::string_view h(reinterpret_cast<const char*>(head.data()), std::min<std::size_t>(head.size(), 16));
  return !plugin_for("", h).empty();
}

OpenResult open_imagestack(const std::string& path, const ImportOptions& options) {
  if (options.variable || options.dataset || options.time_index || options.rescale)
    return brickfmt::invalid_argument("image stack '" + path +
                                      "': --variable, --dataset, --time and --rescale apply to netCDF / HDF5 only");
  BRICKFMT_ASSIGN_OR_RETURN(FileList list, list_files(path, options));

  // Every page of every file, checked against the first before anything is sized.
  std::vector<Slice> slices;
  SliceShape first;
  OIIO::ImageSpec first_spec;
  std::string first_where, format;
  std::uint64_t pages_total = 0;
  bool multi_page = false;
  for (std::size_t f = 0; f < list.files.size(); ++f) {
    const std::string& file = list.files[f];
    BRICKFMT_ASSIGN_OR_RETURN(auto in, open_image(file));
    if (f == 0) format = in->format_name();
    int pages = 0;
    for (;; ++pages) {
      if (pages >= kMaxPages) return brickfmt::unsupported("image '" + file + "' has more than 2^20 pages");
      if (pages > 0 && !in->seek_subimage(pages, 0)) {
        (void)in->geterror();
        break;
      }
      const OIIO::ImageSpec& spec = in->spec();
      const std::string where = "'" + file + "'" + (pages > 0 ? " page " + std::to_string(pages) : "");
      if (spec.depth != 1)
        return brickfmt::unsupported("image " + where + " is a 3-D image (depth " + std::to_string(spec.depth) +
                                     "); only 2-D slices are supported");
      if (spec.deep) return brickfmt::unsupported("image " + where + " is a deep image; not supported");
      const SliceShape shape = shape_of(spec);
      if (slices.empty()) {
        if (spec.width < 1 || spec.height < 1)
          return brickfmt::corrupt("image " + where + " has size " + std::to_string(spec.width) + "x" +
                                   std::to_string(spec.height));
        if (spec.nchannels < 1 || spec.nchannels > 4)
          return brickfmt::unsupported("image " + where + " has " + std::to_string(spec.nchannels) +
                                       " channels; 1 to 4 are supported");
        if (!map_type(spec.format))
          return brickfmt::unsupported("image " + where + ": pixel type " + shape.type + " is not supported");
        first = shape;
        first_spec = spec;
        first_where = where;
      } else if (!(shape == first)) {
        return brickfmt::invalid_argument("image " + where + " is " + shape.text() + ", but the first slice " +
                                          first_where + " is " + first.text() +
                                          ": all slices must share size, channels and type");
      }
      slices.push_back({static_cast<std::uint32_t>(f), pages});
      if (slices.size() > kMaxAxisExtent) return brickfmt::unsupported("'" + path + "': more than 2^31 slices");
    }
    pages_total += static_cast<std::uint64_t>(pages);
    multi_page |= pages > 1;
  }

  brickfmt::VolumeDesc desc;
  desc.type = *map_type(first_spec.format);
  if (!first_spec.channelformats.empty()) desc.type = VoxelType::kF32;  // mixed channel types: read as float
  desc.components = static_cast<std::uint32_t>(first.channels);
  desc.dims = {static_cast<std::uint64_t>(first.width), static_cast<std::uint64_t>(first.height), slices.size()};
  BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, desc.voxel_bytes()));

  std::vector<std::string> warnings;
  if (!list.skipped.empty()) {
    std::string names;
    for (std::size_t i = 0; i < list.skipped.size() && i < 3; ++i) names += (i ? ", " : "") + list.skipped[i];
    warnings.push_back("directory '" + path + "': skipped " + std::to_string(list.skipped.size()) +
                       " file(s) that are not images (" + names + (list.skipped.size() > 3 ? ", ..." : "") + ")");
  }
  if (first_spec.format.basetype == OIIO::TypeDesc::HALF || !first_spec.channelformats.empty())
    warnings.push_back("image stack '" + path + "': " + first.type + " pixels are stored as float32");

  auto& md = desc.metadata;
  auto set = [&](const std::string& k, std::string v) { brickfmt::set_metadata(md, k, std::move(v)); };
  set("source_format", "imagestack");
  set("source_file", base_name(path));
  set("image.format", format);
  set("image.stack", list.kind);
  set("image.files", std::to_string(list.files.size()));
  if (multi_page) set("image.pages", std::to_string(pages_total));
  set("image.type", first.type);
  std::string channels;
  for (const auto& c : first_spec.channelnames) channels += (channels.empty() ? "" : ",") + c;
  if (!channels.empty()) set("image.channels", channels);
  if (const int bits = first_spec.get_int_attribute("oiio:BitsPerSample", 0); bits > 0)
    set("image.bits_per_sample", std::to_string(bits));
  if (const int o = first_spec.get_int_attribute("Orientation", 1); o != 1) set("image.orientation", std::to_string(o));
  set("image.axes", "x = columns, y = rows from the top, z = slices in natural file-name order");
  if (brickfmt::voxel_type_size(desc.type) > 1) {
    auto head = read_file_head(list.files[0], 8);
    if (head && head->size() >= 2) {
      if (head->rfind("II", 0) == 0) set("original_byte_order", "little");
      if (head->rfind("MM", 0) == 0 || head->rfind("\x89PNG", 0) == 0) set("original_byte_order", "big");
    }
  }
  for (const auto& p : first_spec.extra_attribs) {
    const OIIO::TypeDesc t = p.type();
    if (p.nvalues() > 16 || t.arraylen > 16) continue;  // ICC profiles, EXIF blobs, thumbnails
    if (t.basetype == OIIO::TypeDesc::STRING || t.basetype == OIIO::TypeDesc::FLOAT ||
        t.basetype == OIIO::TypeDesc::INT || t.basetype == OIIO::TypeDesc::UINT ||
        t.basetype == OIIO::TypeDesc::DOUBLE || t.basetype == OIIO::TypeDesc::INT16 ||
        t.basetype == OIIO::TypeDesc::UINT16)
      set("image.attr." + p.name().string(), clip(p.get_string(16)));
  }
  apply_imagej_geometry(first_spec, desc);
  sanitize_geometry(desc);
  BRICKFMT_RETURN_IF_ERROR(apply_header_options(path, options, desc));
  return std::unique_ptr<VolumeInput>(
      new ImageStackInput(std::move(desc), std::move(list.files), std::move(slices), std::move(warnings)));
}

}  // namespace brickconv
