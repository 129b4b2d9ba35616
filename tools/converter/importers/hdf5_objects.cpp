#include "hdf5_objects.hpp"

#include <atomic>

#include "importer_common.hpp"

namespace brickconv::detail {

using brickfmt::VoxelType;

namespace {

constexpr std::size_t kMaxListedDatasets = 100000;
constexpr std::size_t kMaxAttributesRecorded = 256;
constexpr hssize_t kMaxAttributeValues = 64;

herr_t walk_error(unsigned /*n*/, const H5E_error2_t* e, void* data) {
  auto* out = static_cast<std::string*>(data);
  if (e && e->desc && *e->desc) *out = e->desc;  // walking downwards: the last one is the deepest
  return 0;
}

const char* class_text(H5T_class_t c) {
  static constexpr std::pair<H5T_class_t, const char*> kNames[] = {
      {H5T_INTEGER, "integer"},     {H5T_FLOAT, "float"},   {H5T_STRING, "string"},
      {H5T_BITFIELD, "bitfield"},   {H5T_OPAQUE, "opaque"}, {H5T_COMPOUND, "compound"},
      {H5T_REFERENCE, "reference"}, {H5T_ENUM, "enum"},     {H5T_VLEN, "variable-length"},
      {H5T_ARRAY, "array"}};
  for (const auto& [k, name] : kNames) {
    if (k == c) return name;
  }
  return "unknown";
}

// The file image callbacks of open_file_image: the core driver's buffer is the image
// itself (malloc hands it out, memcpy onto itself is nothing), and nothing is freed;
// the user data is the caller's FileImage, shared by every copy of the property list.
void* image_malloc(std::size_t size, H5FD_file_image_op_t, void* udata) {
  auto* image = static_cast<FileImage*>(udata);
  return size == image->size ? image->data : nullptr;
}
void* image_memcpy(void* dest, const void* src, std::size_t size, H5FD_file_image_op_t, void* udata) {
  auto* image = static_cast<FileImage*>(udata);
  return dest == src && dest == image->data && size <= image->size ? dest : nullptr;
}
void* image_realloc(void*, std::size_t, H5FD_file_image_op_t, void*) { return nullptr; }  // read-only
herr_t image_free(void*, H5FD_file_image_op_t, void*) { return 0; }
void* udata_copy(void* udata) { return udata; }
herr_t udata_free(void*) { return 0; }

herr_t visit_link(hid_t group, const char* name, const H5L_info_t* info, void* data) {
  auto* v = static_cast<DatasetListing*>(data);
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
      brickfmt::set_metadata(*v->md, std::string("hdf5.attr.") + name, clip_text(*text));
    } else if (auto nums = attr_numbers(loc, name)) {
      brickfmt::set_metadata(*v->md, std::string("hdf5.attr.") + name, clip_text(format_doubles(*nums)));
    }
  } catch (...) {
    return -1;
  }
  return 0;
}

}  // namespace

Hid open_file_image(FileImage& image) {
  if (image.data == nullptr || image.size == 0) return Hid();
  Hid fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5FD_file_image_callbacks_t callbacks{image_malloc, image_memcpy, image_realloc, image_free,
                                        udata_copy,   udata_free,   &image};
  if (!fapl.valid() || H5Pset_fapl_core(fapl.get(), 64 << 10, false) < 0 ||
      H5Pset_file_image_callbacks(fapl.get(), &callbacks) < 0 ||
      H5Pset_file_image(fapl.get(), image.data, image.size) < 0)
    return Hid();
  // A name of its own: HDF5 refuses to open a second file of a name already open. (Its
  // core driver also tries open(2) on the name, finds nothing, and reads the image;
  // were there such a file, the image's bytes would still be the ones read.)
  static std::atomic<std::uint64_t> opened{0};
  const std::string name = "brickconv_image_" + std::to_string(opened++);
  return Hid(H5Fopen(name.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose);
}

void silence_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

std::string hdf5_error() {
  std::string msg;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, walk_error, &msg);
  H5Eclear2(H5E_DEFAULT);
  return msg.empty() ? "HDF5 library error" : msg;
}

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

std::vector<hsize_t> extent_of(hid_t dset) {
  Hid space(H5Dget_space(dset), H5Sclose);
  if (!space.valid()) return {};
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0 || rank > H5S_MAX_RANK) return {};
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0) return {};
  return dims;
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

DatasetListing list_datasets_in(hid_t file) {
  DatasetListing listing;
  if (H5Lvisit(file, H5_INDEX_NAME, H5_ITER_INC, visit_link, &listing) < 0) listing.error = hdf5_error();
  return listing;
}

void record_attributes(hid_t dset, brickfmt::Metadata& md) {
  AttrVisit av{&md};
  H5Aiterate2(dset, H5_INDEX_NAME, H5_ITER_INC, nullptr, visit_attribute, &av);
  H5Eclear2(H5E_DEFAULT);
}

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

}  // namespace brickconv::detail
