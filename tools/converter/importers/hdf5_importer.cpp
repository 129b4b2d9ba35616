// HDF5 through the HDF5 C library: one 3-D dataset of any integer or float
// type, in either byte order, stored contiguous, compact or chunked (with any
// filter the library can decode: deflate, shuffle, ...).
//
// The dataset: --dataset /group/name, else the only 3-D integer or float
// dataset in the file, else a list and an error. Axes in C order: the last
// dimension is x, the first z. Spacing from the first of the attributes
// element_size_um (the Fiji / ilastik convention, micrometres), spacing or
// resolution found on the dataset or one of its parent groups; one value (all
// axes) or three, in the dataset's dimension order (z, y, x). --spacing wins.
//
// Slabs are hyperslabs read by H5Dread with the little-endian memory type of
// the file's type (HDF5 converts the byte order), in blocks of whole slices
// aligned to the dataset's chunks, so each chunk is decompressed once.
#include <hdf5.h>

#include <array>
#include <cmath>
#include <cstring>
#include <utility>

#include "data_source.hpp"
#include "importer_common.hpp"
#include "importers.hpp"
#include "slab_blocks.hpp"

namespace brickconv {
namespace {

using brickfmt::Status;
using brickfmt::VoxelType;
using namespace detail;

constexpr std::size_t kMaxListedDatasets = 100000;
constexpr std::size_t kMaxAttributesRecorded = 256;
constexpr std::size_t kMaxMetadataText = 4096;
constexpr hssize_t kMaxAttributeValues = 64;

// Owns an HDF5 identifier and closes it with the right function.
class Hid {
 public:
  Hid() = default;
  Hid(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Hid(Hid&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)), close_(o.close_) {}
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
      close_ = o.close_;
    }
    return *this;
  }
  ~Hid() { reset(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = H5I_INVALID_HID;
  }
  hid_t id_ = H5I_INVALID_HID;
  herr_t (*close_)(hid_t) = nullptr;
};

// HDF5 prints its error stack to stderr unless told not to; the importer
// reports errors itself. Also returns the library's deepest error description.
void silence_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

herr_t walk_error(unsigned /*n*/, const H5E_error2_t* e, void* data) {
  auto* out = static_cast<std::string*>(data);
  if (e && e->desc && *e->desc) *out = e->desc;  // walking downwards: the last one is the deepest
  return 0;
}

std::string hdf5_error() {
  std::string msg;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, walk_error, &msg);
  H5Eclear2(H5E_DEFAULT);
  return msg.empty() ? "HDF5 library error" : msg;
}

std::string clip(std::string s) {
  if (s.size() > kMaxMetadataText) s = s.substr(0, kMaxMetadataText) + "...";
  return s;
}

struct DataType {
  VoxelType type;
  hid_t memory;  // a predefined type: never closed
};

std::optional<DataType> map_type(hid_t ftype) {
  const H5T_class_t cls = H5Tget_class(ftype);
  const std::size_t size = H5Tget_size(ftype);
  if (cls == H5T_INTEGER) {
    const bool sign = H5Tget_sign(ftype) == H5T_SGN_2;
    if (size == 0 || size > 8) return std::nullopt;
    if (size <= 1) return sign ? DataType{VoxelType::kI8, H5T_STD_I8LE} : DataType{VoxelType::kU8, H5T_STD_U8LE};
    if (size <= 2) return sign ? DataType{VoxelType::kI16, H5T_STD_I16LE} : DataType{VoxelType::kU16, H5T_STD_U16LE};
    if (size <= 4) return sign ? DataType{VoxelType::kI32, H5T_STD_I32LE} : DataType{VoxelType::kU32, H5T_STD_U32LE};
    return sign ? DataType{VoxelType::kI64, H5T_STD_I64LE} : DataType{VoxelType::kU64, H5T_STD_U64LE};
  }
  if (cls == H5T_FLOAT) {
    if (size == 0 || size > 8) return std::nullopt;
    if (size <= 4) return DataType{VoxelType::kF32, H5T_IEEE_F32LE};
    return DataType{VoxelType::kF64, H5T_IEEE_F64LE};
  }
  return std::nullopt;
}

const char* class_text(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER:
      return "integer";
    case H5T_FLOAT:
      return "float";
    case H5T_STRING:
      return "string";
    case H5T_BITFIELD:
      return "bitfield";
    case H5T_OPAQUE:
      return "opaque";
    case H5T_COMPOUND:
      return "compound";
    case H5T_REFERENCE:
      return "reference";
    case H5T_ENUM:
      return "enum";
    case H5T_VLEN:
      return "variable-length";
    case H5T_ARRAY:
      return "array";
    default:
      return "unknown";
  }
}

std::string type_text(hid_t ftype) {
  const H5T_class_t cls = H5Tget_class(ftype);
  std::string s = class_text(cls);
  if (cls == H5T_INTEGER || cls == H5T_FLOAT) {
    s = (cls == H5T_FLOAT ? "float" : (H5Tget_sign(ftype) == H5T_SGN_2 ? "int" : "uint")) +
        std::to_string(H5Tget_size(ftype) * 8);
    const H5T_order_t o = H5Tget_order(ftype);
    if (H5Tget_size(ftype) > 1) s += o == H5T_ORDER_BE ? " big-endian" : o == H5T_ORDER_LE ? " little-endian" : "";
  }
  return s;
}

// --- listing datasets ---------------------------------------------------------

struct DatasetEntry {
  std::string path;
  std::vector<hsize_t> dims;
  bool numeric = false;
  std::string type;
};

struct Visit {
  std::vector<DatasetEntry> found;
};

std::vector<hsize_t> extent_of(hid_t dset) {
  Hid space(H5Dget_space(dset), H5Sclose);
  if (!space.valid()) return {};
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0 || rank > H5S_MAX_RANK) return {};
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0) return {};
  return dims;
}

herr_t visit_link(hid_t group, const char* name, const H5L_info_t* info, void* data) {
  auto* v = static_cast<Visit*>(data);
  if (!info || info->type != H5L_TYPE_HARD) return 0;  // soft and external links may leave the file
  if (v->found.size() >= kMaxListedDatasets) return 1;
  try {
    Hid obj(H5Oopen(group, name, H5P_DEFAULT), H5Oclose);
    if (!obj.valid() || H5Iget_type(obj.get()) != H5I_DATASET) return 0;
    DatasetEntry e;
    e.path = std::string("/") + name;
    e.dims = extent_of(obj.get());
    Hid t(H5Dget_type(obj.get()), H5Tclose);
    if (t.valid()) {
      e.numeric = map_type(t.get()).has_value();
      e.type = type_text(t.get());
    }
    v->found.push_back(std::move(e));
  } catch (...) {
    return -1;  // no exception may cross the C library
  }
  return 0;
}

std::string describe(const DatasetEntry& e) {
  std::string s = e.path + " (";
  for (std::size_t i = 0; i < e.dims.size(); ++i) s += (i ? "x" : "") + std::to_string(e.dims[i]);
  return s + (e.dims.empty() ? "scalar" : "") + " " + e.type + ")";
}

std::string list_datasets(const std::vector<DatasetEntry>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size() && i < 20; ++i) s += (i ? ", " : "") + describe(v[i]);
  if (v.size() > 20) s += ", ...";
  return s.empty() ? "none" : s;
}

// --- attributes -----------------------------------------------------------------

std::optional<std::vector<double>> attr_numbers(hid_t obj, const char* name) {
  if (H5Aexists(obj, name) <= 0) return std::nullopt;
  Hid a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!a.valid()) return std::nullopt;
  Hid t(H5Aget_type(a.get()), H5Tclose);
  Hid s(H5Aget_space(a.get()), H5Sclose);
  if (!t.valid() || !s.valid()) return std::nullopt;
  const H5T_class_t cls = H5Tget_class(t.get());
  const hssize_t n = H5Sget_simple_extent_npoints(s.get());
  if ((cls != H5T_INTEGER && cls != H5T_FLOAT) || n <= 0 || n > kMaxAttributeValues) return std::nullopt;
  std::vector<double> v(static_cast<std::size_t>(n));
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, v.data()) < 0) return std::nullopt;
  return v;
}

std::optional<std::string> attr_text(hid_t a) {
  Hid t(H5Aget_type(a), H5Tclose);
  Hid s(H5Aget_space(a), H5Sclose);
  if (!t.valid() || !s.valid() || H5Tget_class(t.get()) != H5T_STRING) return std::nullopt;
  if (H5Sget_simple_extent_npoints(s.get()) != 1) return std::nullopt;
  if (H5Tis_variable_str(t.get()) > 0) {
    Hid mt(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mt.get(), H5T_VARIABLE);
    char* p = nullptr;
    if (H5Aread(a, mt.get(), &p) < 0 || !p) return std::nullopt;
    std::string out(p);
    H5free_memory(p);
    return out;
  }
  const std::size_t size = H5Tget_size(t.get());
  if (size == 0 || size > (1u << 20)) return std::nullopt;
  Hid mt(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mt.get(), size + 1);
  H5Tset_strpad(mt.get(), H5T_STR_NULLTERM);
  std::string buf(size + 1, '\0');
  if (H5Aread(a, mt.get(), buf.data()) < 0) return std::nullopt;
  return std::string(trim(buf.substr(0, buf.find('\0'))));
}

struct AttrVisit {
  brickfmt::Metadata* md;
  std::size_t count = 0;
};

herr_t visit_attribute(hid_t loc, const char* name, const H5A_info_t* /*info*/, void* data) {
  auto* v = static_cast<AttrVisit*>(data);
  if (++v->count > kMaxAttributesRecorded) return 1;
  try {
    Hid a(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
    if (!a.valid()) return 0;
    if (auto text = attr_text(a.get())) {
      brickfmt::set_metadata(*v->md, std::string("hdf5.attr.") + name, clip(*text));
    } else if (auto nums = attr_numbers(loc, name)) {
      brickfmt::set_metadata(*v->md, std::string("hdf5.attr.") + name, clip(format_doubles(*nums)));
    }
  } catch (...) {
    return -1;
  }
  return 0;
}

// Spacing attributes on the dataset, then on each group above it.
struct SpacingFound {
  std::array<double, 3> xyz{1, 1, 1};
  std::string source;
  bool micrometres = false;
};

std::optional<SpacingFound> find_spacing(hid_t file, const std::string& dataset_path, hid_t dset,
                                         std::vector<std::string>& warnings, const std::string& where) {
  std::vector<std::string> owners{dataset_path};
  for (std::string p = dataset_path; p.size() > 1;) {
    const auto slash = p.rfind('/');
    p = slash == 0 ? "/" : p.substr(0, slash);
    owners.push_back(p);
  }
  for (std::size_t i = 0; i < owners.size(); ++i) {
    Hid obj = i == 0 ? Hid() : Hid(H5Oopen(file, owners[i].c_str(), H5P_DEFAULT), H5Oclose);
    const hid_t id = i == 0 ? dset : obj.get();
    if (id < 0) continue;
    for (const char* name : {"element_size_um", "spacing", "resolution"}) {
      auto v = attr_numbers(id, name);
      if (!v) continue;
      if (v->size() != 1 && v->size() != 3) {
        warnings.push_back(where + "attribute " + name + " on " + owners[i] + " has " + std::to_string(v->size()) +
                           " values (1 or 3 expected); ignored");
        continue;
      }
      SpacingFound s;
      for (int k = 0; k < 3; ++k)
        s.xyz[static_cast<std::size_t>(k)] = v->size() == 1 ? (*v)[0] : (*v)[2 - static_cast<std::size_t>(k)];
      s.source = std::string(name) + " on " + owners[i] + " (" + format_doubles(*v) + ", order z y x)";
      s.micrometres = std::string_view(name) == "element_size_um";
      return s;
    }
  }
  return std::nullopt;
}

// --- the source -------------------------------------------------------------------

class Hdf5Input final : public VolumeInput {
 public:
  Hdf5Input(brickfmt::VolumeDesc desc, Hid file, Hid dset, hid_t memtype, std::uint64_t block_slices,
            std::vector<std::string> warnings, std::string source)
      : desc_(std::move(desc)),
        file_(std::move(file)),
        dset_(std::move(dset)),
        memtype_(memtype),
        blocks_(desc_.dims[0] * desc_.dims[1] * desc_.voxel_bytes(), desc_.dims[2], block_slices),
        warnings_(std::move(warnings)),
        source_(std::move(source)) {}
  std::string_view format_name() const override { return "hdf5"; }
  const brickfmt::VolumeDesc& describe() const override { return desc_; }
  std::vector<std::string> warnings() const override { return warnings_; }

  Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override {
    BRICKFMT_RETURN_IF_ERROR(check_slab_request(desc_, z0, nz, out.size()));
    try {
      return blocks_.read(z0, nz, out, [this](std::uint64_t bz, std::uint64_t bn, std::span<std::byte> dst) {
        return read_block(bz, bn, dst);
      });
    } catch (const std::bad_alloc&) {
      return brickfmt::out_of_memory("HDF5 '" + source_ + "': out of memory reading slices");
    }
  }

 private:
  Status read_block(std::uint64_t bz, std::uint64_t bn, std::span<std::byte> dst) {
    const std::array<hsize_t, 3> start{bz, 0, 0};
    const std::array<hsize_t, 3> count{bn, desc_.dims[1], desc_.dims[0]};
    Hid fspace(H5Dget_space(dset_.get()), H5Sclose);
    Hid mspace(H5Screate_simple(3, count.data(), nullptr), H5Sclose);
    if (!fspace.valid() || !mspace.valid() ||
        H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) < 0 ||
        H5Dread(dset_.get(), memtype_, mspace.get(), fspace.get(), H5P_DEFAULT, dst.data()) < 0)
      return brickfmt::corrupt("HDF5 '" + source_ + "': reading slices " + std::to_string(bz) + ".." +
                               std::to_string(bz + bn - 1) + ": " + hdf5_error());
    return Status::ok();
  }

  brickfmt::VolumeDesc desc_;
  Hid file_, dset_;
  hid_t memtype_;
  SlabBlocks blocks_;
  std::vector<std::string> warnings_;
  std::string source_;
};

bool has_hdf5_signature(std::span<const std::byte> head) {
  static constexpr char kSig[] = "\x89HDF\r\n\x1a\n";
  for (std::size_t off : {0u, 512u, 1024u, 2048u}) {
    if (head.size() >= off + 8 && std::memcmp(head.data() + off, kSig, 8) == 0) return true;
  }
  return false;
}

}  // namespace

bool probe_hdf5(const std::string& path, std::span<const std::byte> head) {
  return has_hdf5_signature(head) || ends_with_ci(path, ".h5") || ends_with_ci(path, ".hdf5") ||
         ends_with_ci(path, ".he5") || ends_with_ci(path, ".hdf");
}

OpenResult open_hdf5(const std::string& path, const ImportOptions& options) {
  const std::string where = "HDF5 '" + path + "': ";
  if (options.variable) return brickfmt::invalid_argument(where + "--variable is for netCDF files; use --dataset");
  if (options.time_index || options.rescale)
    return brickfmt::invalid_argument(where + "--time and --rescale apply to netCDF files only");
  std::uint64_t file_size = 0;
  {
    BRICKFMT_ASSIGN_OR_RETURN(FileHandle probe, FileHandle::open(path));  // kIo for a missing file
    file_size = probe.size();
  }
  silence_hdf5();
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.valid()) return brickfmt::corrupt("'" + path + "' is not a readable HDF5 file: " + hdf5_error());

  Visit visit;
  const herr_t vrc = H5Lvisit(file.get(), H5_INDEX_NAME, H5_ITER_INC, visit_link, &visit);
  const std::string visit_error = vrc < 0 ? hdf5_error() : "";

  std::string dpath;
  if (options.dataset) {
    dpath = *options.dataset;
    if (dpath.empty() || dpath[0] != '/') dpath = "/" + dpath;
  } else {
    std::vector<const DatasetEntry*> candidates;
    for (const auto& e : visit.found) {
      if (e.numeric && e.dims.size() == 3) candidates.push_back(&e);
    }
    if (candidates.size() != 1) {
      if (vrc < 0 && candidates.empty()) return brickfmt::corrupt(where + "cannot list the datasets: " + visit_error);
      if (candidates.empty())
        return brickfmt::unsupported(where +
                                     "no 3-D integer or float dataset (datasets: " + list_datasets(visit.found) + ")");
      std::string names;
      for (const auto* e : candidates) names += (names.empty() ? "" : ", ") + describe(*e);
      return brickfmt::invalid_argument(where + std::to_string(candidates.size()) +
                                        " 3-D datasets; choose one with --dataset: " + names);
    }
    dpath = candidates[0]->path;
  }

  // The dataset, checked object by object so a wrong path gets a clear message.
  Hid obj(H5Oopen(file.get(), dpath.c_str(), H5P_DEFAULT), H5Oclose);
  if (!obj.valid()) {
    H5Eclear2(H5E_DEFAULT);
    return brickfmt::invalid_argument(where + "no dataset '" + dpath + "' (datasets: " + list_datasets(visit.found) +
                                      ")");
  }
  if (H5Iget_type(obj.get()) != H5I_DATASET)
    return brickfmt::invalid_argument(where + "'" + dpath +
                                      "' is a group, not a dataset (datasets: " + list_datasets(visit.found) + ")");
  obj = Hid();
  Hid dset(H5Dopen2(file.get(), dpath.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dset.valid()) return brickfmt::corrupt(where + "cannot open dataset '" + dpath + "': " + hdf5_error());
  const std::string dwhere = where + "dataset '" + dpath + "': ";

  Hid space(H5Dget_space(dset.get()), H5Sclose);
  if (!space.valid()) return brickfmt::corrupt(dwhere + "no dataspace: " + hdf5_error());
  if (H5Sget_simple_extent_type(space.get()) != H5S_SIMPLE)
    return brickfmt::invalid_argument(dwhere + "is a scalar or empty dataset, not a volume");
  const std::vector<hsize_t> dims = extent_of(dset.get());
  if (dims.size() != 3) {
    std::string shape;
    for (std::size_t i = 0; i < dims.size(); ++i) shape += (i ? "x" : "") + std::to_string(dims[i]);
    return brickfmt::invalid_argument(dwhere + "has " + std::to_string(dims.size()) + " dimensions (" + shape +
                                      "); a volume needs 3");
  }
  Hid ftype(H5Dget_type(dset.get()), H5Tclose);
  if (!ftype.valid()) return brickfmt::corrupt(dwhere + "no datatype: " + hdf5_error());
  const auto dt = map_type(ftype.get());
  if (!dt)
    return brickfmt::unsupported(dwhere + "type " + type_text(ftype.get()) + " (" +
                                 std::to_string(H5Tget_size(ftype.get())) +
                                 " bytes) is not supported (integers and floats of up to 8 bytes)");

  brickfmt::VolumeDesc desc;
  desc.type = dt->type;
  desc.dims = {dims[2], dims[1], dims[0]};
  BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, desc.voxel_bytes()));

  std::vector<std::string> warnings;
  auto& md = desc.metadata;
  auto set = [&](const std::string& k, std::string v) { brickfmt::set_metadata(md, k, std::move(v)); };
  set("source_format", "hdf5");
  set("source_file", base_name(path));
  set("hdf5.dataset", dpath);
  set("hdf5.type", type_text(ftype.get()));
  if (H5Tget_size(ftype.get()) > 1) {
    const H5T_order_t o = H5Tget_order(ftype.get());
    set("original_byte_order", o == H5T_ORDER_BE ? "big" : "little");
  }

  std::uint64_t chunk_z = 1;
  Hid dcpl(H5Dget_create_plist(dset.get()), H5Pclose);
  if (dcpl.valid()) {
    const H5D_layout_t layout = H5Pget_layout(dcpl.get());
    set("hdf5.layout", layout == H5D_CHUNKED      ? "chunked"
                       : layout == H5D_CONTIGUOUS ? "contiguous"
                       : layout == H5D_COMPACT    ? "compact"
                       : layout == H5D_VIRTUAL    ? "virtual"
                                                  : "unknown");
    if (layout == H5D_CONTIGUOUS) {
      // Stored bytes must lie inside the file (a damaged header may claim any size).
      const haddr_t offset = H5Dget_offset(dset.get());
      hsize_t userblock = 0;
      Hid fcpl(H5Fget_create_plist(file.get()), H5Pclose);
      if (fcpl.valid()) H5Pget_userblock(fcpl.get(), &userblock);
      const std::uint64_t bytes = brickfmt::product(desc.dims) * H5Tget_size(ftype.get());
      if (offset != HADDR_UNDEF && (offset > file_size || bytes > file_size - offset + userblock))
        return brickfmt::corrupt(dwhere + "its " + std::to_string(bytes) + " bytes of data at byte " +
                                 std::to_string(offset) + " run past the end of the file (" +
                                 std::to_string(file_size) + " bytes)");
    }
    if (layout == H5D_CHUNKED) {
      std::array<hsize_t, 3> chunk{};
      if (H5Pget_chunk(dcpl.get(), 3, chunk.data()) == 3) {
        chunk_z = std::max<hsize_t>(chunk[0], 1);
        set("hdf5.chunks", std::to_string(chunk[0]) + " " + std::to_string(chunk[1]) + " " + std::to_string(chunk[2]));
      }
    }
    const int nfilters = H5Pget_nfilters(dcpl.get());
    std::string filters;
    for (int i = 0; i < nfilters && i < 32; ++i) {
      unsigned flags = 0, config = 0;
      std::size_t nelmts = 8;
      std::array<unsigned, 8> cd{};
      char name[256] = {};
      const H5Z_filter_t id =
          H5Pget_filter2(dcpl.get(), static_cast<unsigned>(i), &flags, &nelmts, cd.data(), sizeof name, name, &config);
      if (id < 0) continue;
      std::string label = name[0] ? name : "filter " + std::to_string(id);
      if (id == H5Z_FILTER_DEFLATE && nelmts >= 1) label = "deflate(" + std::to_string(cd[0]) + ")";
      filters += (filters.empty() ? "" : ", ") + label;
      if (H5Zfilter_avail(id) <= 0) {
        H5Eclear2(H5E_DEFAULT);
        return brickfmt::unsupported(dwhere + "compressed with " + label + " (HDF5 filter " + std::to_string(id) +
                                     "), which this HDF5 library cannot decode");
      }
    }
    if (!filters.empty()) set("hdf5.filters", filters);
    H5D_fill_value_t fill_state = H5D_FILL_VALUE_UNDEFINED;
    if (H5Pfill_value_defined(dcpl.get(), &fill_state) >= 0 && fill_state == H5D_FILL_VALUE_USER_DEFINED) {
      double fill = 0;
      if (H5Pget_fill_value(dcpl.get(), H5T_NATIVE_DOUBLE, &fill) >= 0) set("fill_value", format_double(fill));
    }
  }
  H5Eclear2(H5E_DEFAULT);

  if (auto sp = find_spacing(file.get(), dpath, dset.get(), warnings, dwhere)) {
    desc.spacing = sp->xyz;
    set("spacing_source", sp->source);
    if (sp->micrometres) set("spatial_units", "um");
  }
  AttrVisit av{&md};
  H5Aiterate2(dset.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, visit_attribute, &av);
  H5Eclear2(H5E_DEFAULT);
  set("hdf5.axes", "x=dimension 2, y=dimension 1, z=dimension 0 (C order)");
  sanitize_geometry(desc);
  BRICKFMT_RETURN_IF_ERROR(apply_header_options(path, options, desc));

  const std::uint64_t slice_bytes = desc.dims[0] * desc.dims[1] * desc.voxel_bytes();
  const std::uint64_t block = choose_block_slices(slice_bytes, desc.dims[2], chunk_z);
  if (chunk_z > 1 && block % chunk_z != 0)
    warnings.push_back(dwhere + "chunks " + std::to_string(chunk_z) +
                       " slices deep are too large to read whole; each is decompressed more than once");
  return std::unique_ptr<VolumeInput>(
      new Hdf5Input(std::move(desc), std::move(file), std::move(dset), dt->memory, block, std::move(warnings), path));
}

}  // namespace brickconv
