// NIfTI-1 (348-byte header) and NIfTI-2 (540-byte header), either byte order
// (told by sizeof_hdr), as .nii, .nii.gz (inflated forwards, never loaded
// whole) or .hdr + .img pairs. dim[5] vector components are stored as the
// slowest axis; read_slab interleaves them. Geometry: origin and "direction"
// come from the sform when sform_code > 0, else the qform when qform_code > 0
// (nibabel's choice), in NIfTI's RAS+ world space.
#include <array>
#include <cmath>
#include <cstring>

#include "chunked_input.hpp"
#include "data_source.hpp"
#include "importer_common.hpp"
#include "importers.hpp"

namespace brickconv {
namespace {

using brickfmt::Status;
using brickfmt::VoxelType;
using namespace detail;

// Reads header fields at fixed offsets in the header's byte order.
struct HeaderView {
  const std::vector<std::byte>& b;
  bool swap;
  template <class T>
  T get(std::size_t off) const {
    T v;
    std::memcpy(&v, &b[off], sizeof v);
    if (swap) {
      auto bytes = std::as_writable_bytes(std::span<T, 1>(&v, 1));
      swap_bytes(bytes, sizeof v);
    }
    return v;
  }
  std::string text(std::size_t off, std::size_t n) const {
    std::string s(reinterpret_cast<const char*>(&b[off]), n);
    return std::string(trim(s.substr(0, s.find('\0'))));
  }
};

// The parts of either header version the importer uses, widened to one form.
struct NiftiFields {
  int version = 1;
  std::array<std::int64_t, 8> dim{};
  int datatype = 0;
  std::array<double, 8> pixdim{};
  double vox_offset = 0, scl_slope = 0, scl_inter = 0, cal_min = 0, cal_max = 0;
  int qform_code = 0, sform_code = 0, xyzt_units = 0, intent_code = 0;
  std::array<double, 6> quatern{};  // b c d qx qy qz
  std::array<std::array<double, 4>, 3> srow{};
  std::string descrip, intent_name;
  bool single_file = true;
};

// Where the fields lie in each version's header (their types differ: NIfTI-2
// widens dims to int64, reals to double, codes to int32).
struct FieldOffsets {
  std::size_t datatype, dim, pixdim, vox_offset, scl_slope, scl_inter, cal_max, cal_min, descrip, qform_code,
      sform_code, quatern, srow, xyzt_units, intent_code, intent_name;
};
constexpr FieldOffsets kNifti1{70, 40, 76, 108, 112, 116, 124, 128, 148, 252, 254, 256, 280, 123, 68, 328};
constexpr FieldOffsets kNifti2{12, 16, 104, 168, 176, 184, 192, 200, 240, 344, 348, 352, 400, 500, 504, 508};

template <class Dim, class Real, class Code, class VoxOffset, class Units>
void read_fields(const HeaderView& h, const FieldOffsets& o, NiftiFields& f) {
  f.datatype = h.get<std::int16_t>(o.datatype);
  for (std::size_t i = 0; i < 8; ++i) f.dim[i] = h.get<Dim>(o.dim + sizeof(Dim) * i);
  for (std::size_t i = 0; i < 8; ++i) f.pixdim[i] = h.get<Real>(o.pixdim + sizeof(Real) * i);
  f.vox_offset = static_cast<double>(h.get<VoxOffset>(o.vox_offset));
  f.scl_slope = h.get<Real>(o.scl_slope);
  f.scl_inter = h.get<Real>(o.scl_inter);
  f.cal_max = h.get<Real>(o.cal_max);
  f.cal_min = h.get<Real>(o.cal_min);
  f.descrip = h.text(o.descrip, 80);
  f.qform_code = h.get<Code>(o.qform_code);
  f.sform_code = h.get<Code>(o.sform_code);
  for (std::size_t i = 0; i < 6; ++i) f.quatern[i] = h.get<Real>(o.quatern + sizeof(Real) * i);
  for (std::size_t r = 0; r < 3; ++r) {
    for (std::size_t c = 0; c < 4; ++c) f.srow[r][c] = h.get<Real>(o.srow + sizeof(Real) * (4 * r + c));
  }
  f.xyzt_units = static_cast<int>(h.get<Units>(o.xyzt_units));
  f.intent_code = h.get<Code>(o.intent_code);
  f.intent_name = h.text(o.intent_name, 16);
}

Status parse_fields(const std::string& path, const std::vector<std::byte>& b, bool swap, int version, NiftiFields& f) {
  const HeaderView h{b, swap};
  f.version = version;
  if (version == 1) {
    const std::string magic = h.text(344, 4);
    if (magic != "n+1" && magic != "ni1")
      return brickfmt::unsupported("'" + path + "': no NIfTI-1 magic (an Analyze 7.5 header?)");
    f.single_file = magic == "n+1";
    read_fields<std::int16_t, float, std::int16_t, float, std::uint8_t>(h, kNifti1, f);
  } else {
    const std::string magic(reinterpret_cast<const char*>(&b[4]), 8);
    if (magic != std::string("n+2\0\r\n\032\n", 8) && magic != std::string("ni2\0\r\n\032\n", 8))
      return brickfmt::corrupt("'" + path + "': bad NIfTI-2 magic");
    f.single_file = magic[1] == '+';
    read_fields<std::int64_t, double, std::int32_t, std::int64_t, std::int32_t>(h, kNifti2, f);
  }
  return Status::ok();
}

struct DataType {
  VoxelType type;
  std::uint32_t per_voxel;
};

std::optional<DataType> map_datatype(int code) {
  // NIfTI-1's DT_* codes; RGB24 and RGBA32 are interleaved per voxel.
  static constexpr std::pair<int, DataType> kCodes[] = {
      {2, {VoxelType::kU8, 1}},     {4, {VoxelType::kI16, 1}},   {8, {VoxelType::kI32, 1}},
      {16, {VoxelType::kF32, 1}},   {64, {VoxelType::kF64, 1}},  {256, {VoxelType::kI8, 1}},
      {512, {VoxelType::kU16, 1}},  {768, {VoxelType::kU32, 1}}, {1024, {VoxelType::kI64, 1}},
      {1280, {VoxelType::kU64, 1}}, {128, {VoxelType::kU8, 3}},  {2304, {VoxelType::kU8, 4}}};
  for (const auto& [c, t] : kCodes) {
    if (c == code) return t;
  }
  return std::nullopt;
}

bool is_gzip_path(const std::string& p) { return ends_with_ci(p, ".gz"); }

// Reads the header bytes (348 or 540) through the right kind of source.
Status read_header(const InputFiles& files, const std::string& path, std::vector<std::byte>& hdr, bool& swap,
                   int& version) {
  BRICKFMT_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> file, files.open(path));
  const std::uint64_t file_size = file->size();
  std::array<std::byte, 2> magic{};
  if (file_size >= 2) BRICKFMT_RETURN_IF_ERROR(file->read_exact(0, magic));
  const bool gz = magic[0] == std::byte{0x1f} && magic[1] == std::byte{0x8b};
  ChunkSpec spec{.path = path, .encoding = gz ? Encoding::kDeflate : Encoding::kRaw};
  // Claim only the 348 bytes every header has, then widen for NIfTI-2.
  BRICKFMT_ASSIGN_OR_RETURN(
      auto src, open_chunk(files, spec, gz ? 540 : std::min<std::uint64_t>(file_size, 540), VoxelType::kU8));
  hdr.assign(4, std::byte{0});
  if (file_size < 4) return brickfmt::corrupt("'" + path + "' is too short for a NIfTI header");
  BRICKFMT_RETURN_IF_ERROR(src->read(0, hdr).with_context("reading the NIfTI header: "));
  std::int32_t size;
  std::memcpy(&size, hdr.data(), 4);
  const std::int32_t swapped = static_cast<std::int32_t>(__builtin_bswap32(static_cast<std::uint32_t>(size)));
  swap = swapped == 348 || swapped == 540;
  const std::int32_t s = swap ? swapped : size;
  if (s != 348 && s != 540)
    return brickfmt::corrupt("'" + path + "' is not NIfTI: sizeof_hdr is " + std::to_string(size) +
                             " (348 for NIfTI-1, 540 for NIfTI-2, in either byte order)");
  version = s == 348 ? 1 : 2;
  if (!gz && file_size < static_cast<std::uint64_t>(s))
    return brickfmt::corrupt("'" + path + "' is " + std::to_string(file_size) + " bytes; its NIfTI-" +
                             std::to_string(version) + " header alone needs " + std::to_string(s));
  hdr.resize(static_cast<std::size_t>(s));
  return src->read(4, std::span(hdr).subspan(4)).with_context("reading the NIfTI header: ");
}

// The header's dims, datatype and data offset, checked; the volume they describe.
brickfmt::Result<brickfmt::VolumeDesc> describe_volume(const std::string& where, const NiftiFields& f,
                                                       std::uint32_t& planes, std::uint32_t& per_voxel) {
  const std::int64_t nd = f.dim[0];
  if (nd < 1 || nd > 7) return brickfmt::corrupt(where + "dim[0] is " + std::to_string(nd) + "; must be 1..7");
  std::array<std::int64_t, 8> d{};
  for (int i = 1; i <= 7; ++i) {
    d[i] = i <= nd ? f.dim[i] : 1;  // dimensions past dim[0] are ignored, per the standard
    if (d[i] < 1) return brickfmt::corrupt(where + "dim[" + std::to_string(i) + "] is " + std::to_string(d[i]));
  }
  if (d[4] > 1)
    return brickfmt::unsupported(where + "a time series of " + std::to_string(d[4]) +
                                 " volumes (dim[4]); only single volumes are supported");
  if (d[6] > 1 || d[7] > 1) return brickfmt::unsupported(where + "dim[6] and dim[7] must be 1");
  auto dt = map_datatype(f.datatype);
  if (!dt)
    return brickfmt::unsupported(where + "datatype " + std::to_string(f.datatype) +
                                 " (complex, float128 or unknown) is not supported");
  if (d[5] > 4 || d[5] * dt->per_voxel > 4)
    return brickfmt::unsupported(where + std::to_string(d[5]) + " vector components (dim[5]) of datatype " +
                                 std::to_string(f.datatype) + "; at most 4 components in all are supported");
  const std::size_t header_size = f.version == 1 ? 348 : 540;
  if (!std::isfinite(f.vox_offset) || f.vox_offset < 0 || f.vox_offset > 1e15 ||
      f.vox_offset != std::floor(f.vox_offset) || (f.single_file && f.vox_offset < static_cast<double>(header_size)))
    return brickfmt::corrupt(where + "vox_offset " + format_double(f.vox_offset) + " is not a byte offset past the " +
                             std::to_string(header_size) + "-byte header");
  brickfmt::VolumeDesc desc;
  desc.type = dt->type;
  planes = static_cast<std::uint32_t>(d[5]);
  per_voxel = dt->per_voxel;
  desc.components = planes * dt->per_voxel;
  for (int i = 0; i < 3; ++i) {
    desc.dims[i] = static_cast<std::uint64_t>(d[i + 1]);
    desc.spacing[i] = f.pixdim[i + 1];
  }
  return desc;
}

// One stream per vector plane of the data: beside the header for "ni1"/"ni2"
// (.hdr -> .img), else in the same file; gzip told by the data's first bytes.
brickfmt::Result<std::vector<ChunkedData>> data_planes(const FilesPtr& files, const std::string& path,
                                                       const NiftiFields& f, const brickfmt::VolumeDesc& desc,
                                                       std::uint32_t planes, std::uint32_t per_voxel) {
  std::string data_path = path;
  if (!f.single_file) {
    const bool gz = is_gzip_path(path);
    const std::string stem = path.substr(0, path.size() - (gz ? 7 : 4));
    data_path = stem + (gz ? ".img.gz" : ".img");
    if (!ends_with_ci(path, gz ? ".hdr.gz" : ".hdr"))
      return brickfmt::unsupported("NIfTI header '" + path +
                                   "': a two-file (ni1/ni2) header must be named .hdr with its data in .img");
  }
  BRICKFMT_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> data_file, files->open(data_path));
  BRICKFMT_ASSIGN_OR_RETURN(std::string head, read_head(*data_file, 2));
  const bool gz = head.size() == 2 && head[0] == '\x1f' && head[1] == '\x8b';
  const std::uint64_t plane_bytes = brickfmt::product(desc.dims) * per_voxel * brickfmt::voxel_type_size(desc.type);
  std::vector<ChunkedData> streams;
  for (std::uint32_t c = 0; c < planes; ++c) {
    ChunkSpec spec{.path = data_path,
                   .encoding = gz ? Encoding::kDeflate : Encoding::kRaw,
                   .decoded_skip = static_cast<std::uint64_t>(f.vox_offset) + c * plane_bytes};
    BRICKFMT_ASSIGN_OR_RETURN(streams.emplace_back(), ChunkedData::open(files, {spec}, plane_bytes, desc.type));
  }
  return streams;
}

// The header's fields that are not the grid itself, as metadata.
void record_fields(const NiftiFields& f, bool swap, brickfmt::VolumeDesc& desc) {
  auto set = [&](const std::string& k, std::string v) { brickfmt::set_metadata(desc.metadata, k, std::move(v)); };
  set("nifti.version", std::to_string(f.version));
  set("nifti.datatype", std::to_string(f.datatype));
  if (brickfmt::voxel_type_size(desc.type) > 1) set("original_byte_order", swap != kHostBigEndian ? "big" : "little");
  if (std::isfinite(f.scl_slope) && f.scl_slope != 0 && !(f.scl_slope == 1 && f.scl_inter == 0)) {
    set("rescale_slope", format_double(f.scl_slope));
    set("rescale_intercept", format_double(std::isfinite(f.scl_inter) ? f.scl_inter : 0.0));
  }
  if (!f.descrip.empty()) set("nifti.descrip", f.descrip);
  if (!f.intent_name.empty()) set("nifti.intent_name", f.intent_name);
  if (f.intent_code) set("nifti.intent_code", std::to_string(f.intent_code));
  if (f.cal_min != 0 || f.cal_max != 0)
    set("nifti.cal_range", format_double(f.cal_min) + " " + format_double(f.cal_max));
  static constexpr const char* kUnits[] = {"", "m", "mm", "um"};
  if ((f.xyzt_units & 7) >= 1 && (f.xyzt_units & 7) <= 3) set("spatial_units", kUnits[f.xyzt_units & 7]);
  set("nifti.qform_code", std::to_string(f.qform_code));
  set("nifti.qform", format_doubles(f.quatern) + " " + format_double(f.pixdim[0]));  // b c d qx qy qz qfac
  set("nifti.sform_code", std::to_string(f.sform_code));
  std::vector<double> srow;
  for (const auto& r : f.srow) srow.insert(srow.end(), r.begin(), r.end());
  set("nifti.sform", format_doubles(srow));
}

// Origin and axis directions from the sform (sform_code > 0), else the qform
// (qform_code > 0), in NIfTI's RAS+ world space.
void apply_orientation(const NiftiFields& f, brickfmt::VolumeDesc& desc) {
  auto set = [&](const std::string& k, std::string v) { brickfmt::set_metadata(desc.metadata, k, std::move(v)); };
  std::array<std::array<double, 3>, 3> rows{};
  if (f.sform_code > 0) {
    for (int i = 0; i < 3; ++i) {
      desc.origin[i] = f.srow[i][3];
      for (int j = 0; j < 3; ++j) rows[i][j] = f.srow[j][i];  // axis i = column i of the affine
    }
    set("origin_source", "sform");
  } else if (f.qform_code > 0) {
    const double b = f.quatern[0], c = f.quatern[1], q = f.quatern[2];
    const double a = std::sqrt(std::max(0.0, 1.0 - (b * b + c * c + q * q)));
    const double qfac = f.pixdim[0] < 0 ? -1.0 : 1.0;
    const double r[3][3] = {{a * a + b * b - c * c - q * q, 2 * (b * c - a * q), 2 * (b * q + a * c)},
                            {2 * (b * c + a * q), a * a + c * c - b * b - q * q, 2 * (c * q - a * b)},
                            {2 * (b * q - a * c), 2 * (c * q + a * b), a * a + q * q - c * c - b * b}};
    for (int i = 0; i < 3; ++i) {
      desc.origin[i] = f.quatern[3 + i];
      for (int j = 0; j < 3; ++j) rows[i][j] = r[j][i] * (i == 2 ? qfac : 1.0);
    }
    set("origin_source", "qform");
  }
  if (f.sform_code > 0 || f.qform_code > 0) {
    set("direction", format_direction(rows));
    set("space", "RAS");
  }
}

}  // namespace

bool probe_nifti(const InputFiles&, const std::string& path, std::span<const std::byte> head) {
  if (ends_with_ci(path, ".nii") || ends_with_ci(path, ".nii.gz") || ends_with_ci(path, ".hdr") ||
      ends_with_ci(path, ".hdr.gz"))
    return true;
  if (head.size() < 348) return false;
  std::int32_t size;
  std::memcpy(&size, head.data(), 4);
  const auto sw = static_cast<std::int32_t>(__builtin_bswap32(static_cast<std::uint32_t>(size)));
  const char* h = reinterpret_cast<const char*>(head.data());
  if ((size == 348 || sw == 348)) return std::memcmp(h + 344, "n+1", 4) == 0 || std::memcmp(h + 344, "ni1", 4) == 0;
  if ((size == 540 || sw == 540)) return std::memcmp(h + 4, "n+2", 4) == 0 || std::memcmp(h + 4, "ni2", 4) == 0;
  return false;
}

OpenResult open_nifti(const FilesPtr& files, const std::string& path, const ImportOptions& options) {
  std::vector<std::byte> hdr;
  bool swap = false;
  int version = 1;
  BRICKFMT_RETURN_IF_ERROR(read_header(*files, path, hdr, swap, version));
  NiftiFields f;
  BRICKFMT_RETURN_IF_ERROR(parse_fields(path, hdr, swap, version, f));
  std::uint32_t planes = 1, per_voxel = 1;
  BRICKFMT_ASSIGN_OR_RETURN(brickfmt::VolumeDesc desc,
                            describe_volume("NIfTI header '" + path + "': ", f, planes, per_voxel));
  BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, desc.voxel_bytes()));
  BRICKFMT_ASSIGN_OR_RETURN(std::vector<ChunkedData> streams, data_planes(files, path, f, desc, planes, per_voxel));
  brickfmt::set_metadata(desc.metadata, "source_format", "nifti");
  brickfmt::set_metadata(desc.metadata, "source_file", base_name(path));
  record_fields(f, swap, desc);
  apply_orientation(f, desc);
  sanitize_geometry(desc);
  BRICKFMT_RETURN_IF_ERROR(apply_header_options(path, options, desc));
  const bool swap_data = swap && brickfmt::voxel_type_size(desc.type) > 1;
  return std::unique_ptr<VolumeInput>(new ChunkedInput("nifti", std::move(desc), std::move(streams), swap_data));
}

}  // namespace brickconv
