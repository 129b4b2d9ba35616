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
//
// From memory (a MemoryFiles source, a fuzzer's bytes) the file is opened as
// an HDF5 file image through the core driver, read in place (open_file_image).
#include <hdf5.h>

#include <array>
#include <cmath>
#include <cstring>
#include <utility>

#include "blocked_input.hpp"
#include "data_source.hpp"
#include "hdf5_global_heaps.hpp"
#include "hdf5_objects.hpp"
#include "importer_common.hpp"
#include "importers.hpp"

namespace brickconv {
namespace {

using brickfmt::Status;
using namespace detail;

// An open file and the bytes it is read from (an in-memory image stays alive
// with it: the source, holder and image are declared first, so they are released last).
struct Hdf5File {
  std::unique_ptr<ByteSource> source;
  std::vector<std::byte> holder;     // a source neither on disk nor in memory, read whole
  std::unique_ptr<FileImage> image;  // HDF5's user data for an in-memory file: it must not move
  Hid file;
};

class Hdf5Input final : public BlockedInput {
 public:
  Hdf5Input(brickfmt::VolumeDesc desc, Hdf5File file, Hid dset, hid_t memtype, std::uint64_t block_slices,
            std::vector<std::string> warnings, const std::string& path)
      : BlockedInput("hdf5", std::move(desc), block_slices, std::move(warnings), "HDF5 '" + path + "'"),
        file_(std::move(file)),
        dset_(std::move(dset)),
        memtype_(memtype) {}

 private:
  Status read_block(std::uint64_t bz, std::uint64_t bn, std::span<std::byte> dst) override {
    const std::array<hsize_t, 3> start{bz, 0, 0};
    const std::array<hsize_t, 3> count{bn, desc().dims[1], desc().dims[0]};
    Hid fspace(H5Dget_space(dset_.get()), H5Sclose);
    Hid mspace(H5Screate_simple(3, count.data(), nullptr), H5Sclose);
    if (!fspace.valid() || !mspace.valid() ||
        H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) < 0 ||
        H5Dread(dset_.get(), memtype_, mspace.get(), fspace.get(), H5P_DEFAULT, dst.data()) < 0)
      return block_error(bz, bn, hdf5_error());
    return Status::ok();
  }

  Hdf5File file_;
  Hid dset_;
  hid_t memtype_;
};

bool has_hdf5_signature(std::span<const std::byte> head) {
  static constexpr char kSig[] = "\x89HDF\r\n\x1a\n";
  for (std::size_t off : {0u, 512u, 1024u, 2048u}) {
    if (head.size() >= off + 8 && std::memcmp(head.data() + off, kSig, 8) == 0) return true;
  }
  return false;
}

// A disk file by its path; any other source as a file image, in place.
brickfmt::Result<Hdf5File> open_file(const InputFiles& files, const std::string& path) {
  Hdf5File f;
  BRICKFMT_ASSIGN_OR_RETURN(f.source, files.open(path));  // kIo for a missing file
  BRICKFMT_RETURN_IF_ERROR(check_global_heaps(*f.source, "HDF5 '" + path + "'"));
  silence_hdf5();
  if (const std::string* on_disk = f.source->disk_path()) {
    f.file = Hid(H5Fopen(on_disk->c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  } else {
    BRICKFMT_ASSIGN_OR_RETURN(std::span<const std::byte> image, whole_contents(*f.source, f.holder, kMaxVolumeBytes));
    // Read-only and not copied: HDF5 neither writes to nor frees the image.
    f.image = std::make_unique<FileImage>(FileImage{const_cast<std::byte*>(image.data()), image.size()});
    f.file = open_file_image(*f.image);
  }
  if (!f.file.valid()) return brickfmt::corrupt("'" + path + "' is not a readable HDF5 file: " + hdf5_error());
  return f;
}

// --dataset, else the only 3-D integer or float dataset.
brickfmt::Result<std::string> choose_dataset(const std::string& where, const DatasetListing& listing,
                                             const ImportOptions& options) {
  if (options.dataset) {
    std::string dpath = *options.dataset;
    if (dpath.empty() || dpath[0] != '/') dpath = "/" + dpath;
    return dpath;
  }
  std::vector<const DatasetEntry*> candidates;
  for (const auto& e : listing.found) {
    if (e.numeric && e.dims.size() == 3) candidates.push_back(&e);
  }
  if (candidates.size() == 1) return candidates[0]->path;
  if (!listing.error.empty() && candidates.empty())
    return brickfmt::corrupt(where + "cannot list the datasets: " + listing.error);
  if (candidates.empty())
    return brickfmt::unsupported(where + "no 3-D integer or float dataset (datasets: " + list_datasets(listing.found) +
                                 ")");
  std::string names;
  for (const auto* e : candidates) names += (names.empty() ? "" : ", ") + describe(*e);
  return brickfmt::invalid_argument(where + std::to_string(candidates.size()) +
                                    " 3-D datasets; choose one with --dataset: " + names);
}

// The dataset, checked object by object so a wrong path gets a clear message.
brickfmt::Result<Hid> open_dataset(const std::string& where, hid_t file, const std::string& dpath,
                                   const DatasetListing& listing) {
  Hid obj(H5Oopen(file, dpath.c_str(), H5P_DEFAULT), H5Oclose);
  if (!obj.valid()) {
    H5Eclear2(H5E_DEFAULT);
    return brickfmt::invalid_argument(where + "no dataset '" + dpath + "' (datasets: " + list_datasets(listing.found) +
                                      ")");
  }
  if (H5Iget_type(obj.get()) != H5I_DATASET)
    return brickfmt::invalid_argument(where + "'" + dpath +
                                      "' is a group, not a dataset (datasets: " + list_datasets(listing.found) + ")");
  Hid dset(H5Dopen2(file, dpath.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dset.valid()) return brickfmt::corrupt(where + "cannot open dataset '" + dpath + "': " + hdf5_error());
  return dset;
}

// A 3-D integer or float dataset: its extent (x, y, z) and types.
Status describe_dataset(const std::string& dwhere, hid_t dset, Hid& ftype, DataType& type, brickfmt::VolumeDesc& desc) {
  Hid space(H5Dget_space(dset), H5Sclose);
  if (!space.valid()) return brickfmt::corrupt(dwhere + "no dataspace: " + hdf5_error());
  if (H5Sget_simple_extent_type(space.get()) != H5S_SIMPLE)
    return brickfmt::invalid_argument(dwhere + "is a scalar or empty dataset, not a volume");
  const std::vector<hsize_t> dims = extent_of(dset);
  if (dims.size() != 3) {
    std::string shape;
    for (std::size_t i = 0; i < dims.size(); ++i) shape += (i ? "x" : "") + std::to_string(dims[i]);
    return brickfmt::invalid_argument(dwhere + "has " + std::to_string(dims.size()) + " dimensions (" + shape +
                                      "); a volume needs 3");
  }
  ftype = Hid(H5Dget_type(dset), H5Tclose);
  if (!ftype.valid()) return brickfmt::corrupt(dwhere + "no datatype: " + hdf5_error());
  const auto dt = map_type(ftype.get());
  if (!dt)
    return brickfmt::unsupported(dwhere + "type " + type_text(ftype.get()) + " (" +
                                 std::to_string(H5Tget_size(ftype.get())) +
                                 " bytes) is not supported (integers and floats of up to 8 bytes)");
  type = *dt;
  desc.type = dt->type;
  desc.dims = {dims[2], dims[1], dims[0]};
  return Status::ok();
}

const char* layout_text(H5D_layout_t layout) {
  return layout == H5D_CHUNKED      ? "chunked"
         : layout == H5D_CONTIGUOUS ? "contiguous"
         : layout == H5D_COMPACT    ? "compact"
         : layout == H5D_VIRTUAL    ? "virtual"
                                    : "unknown";
}

// Contiguous data must lie inside the file (a damaged header may claim any size).
Status check_contiguous_extent(const std::string& dwhere, hid_t file, hid_t dset, std::uint64_t bytes,
                               std::uint64_t file_size) {
  const haddr_t offset = H5Dget_offset(dset);
  hsize_t userblock = 0;
  Hid fcpl(H5Fget_create_plist(file), H5Pclose);
  if (fcpl.valid()) H5Pget_userblock(fcpl.get(), &userblock);
  if (offset != HADDR_UNDEF && (offset > file_size || bytes > file_size - offset + userblock))
    return brickfmt::corrupt(dwhere + "its " + std::to_string(bytes) + " bytes of data at byte " +
                             std::to_string(offset) + " run past the end of the file (" + std::to_string(file_size) +
                             " bytes)");
  return Status::ok();
}

// The filters, each of which this HDF5 library must be able to decode.
Status check_filters(const std::string& dwhere, hid_t dcpl, brickfmt::Metadata& md) {
  const int nfilters = H5Pget_nfilters(dcpl);
  std::string filters;
  for (int i = 0; i < nfilters && i < 32; ++i) {
    unsigned flags = 0, config = 0;
    std::size_t nelmts = 8;
    std::array<unsigned, 8> cd{};
    char name[256] = {};
    const H5Z_filter_t id =
        H5Pget_filter2(dcpl, static_cast<unsigned>(i), &flags, &nelmts, cd.data(), sizeof name, name, &config);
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
  if (!filters.empty()) brickfmt::set_metadata(md, "hdf5.filters", filters);
  return Status::ok();
}

// Layout, chunking, filters and fill value; returns the chunks' depth in z (1: not chunked).
brickfmt::Result<std::uint64_t> inspect_storage(const std::string& dwhere, hid_t file, hid_t dset,
                                                std::uint64_t data_bytes, std::uint64_t file_size,
                                                brickfmt::Metadata& md) {
  std::uint64_t chunk_z = 1;
  Hid dcpl(H5Dget_create_plist(dset), H5Pclose);
  if (!dcpl.valid()) return chunk_z;
  const H5D_layout_t layout = H5Pget_layout(dcpl.get());
  brickfmt::set_metadata(md, "hdf5.layout", layout_text(layout));
  if (layout == H5D_CONTIGUOUS)
    BRICKFMT_RETURN_IF_ERROR(check_contiguous_extent(dwhere, file, dset, data_bytes, file_size));
  std::array<hsize_t, 3> chunk{};
  if (layout == H5D_CHUNKED && H5Pget_chunk(dcpl.get(), 3, chunk.data()) == 3) {
    chunk_z = std::max<hsize_t>(chunk[0], 1);
    brickfmt::set_metadata(md, "hdf5.chunks",
                           std::to_string(chunk[0]) + " " + std::to_string(chunk[1]) + " " + std::to_string(chunk[2]));
  }
  BRICKFMT_RETURN_IF_ERROR(check_filters(dwhere, dcpl.get(), md));
  H5D_fill_value_t fill_state = H5D_FILL_VALUE_UNDEFINED;
  if (H5Pfill_value_defined(dcpl.get(), &fill_state) >= 0 && fill_state == H5D_FILL_VALUE_USER_DEFINED) {
    double fill = 0;
    if (H5Pget_fill_value(dcpl.get(), H5T_NATIVE_DOUBLE, &fill) >= 0)
      brickfmt::set_metadata(md, "fill_value", format_double(fill));
  }
  return chunk_z;
}

}  // namespace

bool probe_hdf5(const InputFiles&, const std::string& path, std::span<const std::byte> head) {
  return has_hdf5_signature(head) || ends_with_ci(path, ".h5") || ends_with_ci(path, ".hdf5") ||
         ends_with_ci(path, ".he5") || ends_with_ci(path, ".hdf");
}

OpenResult open_hdf5(const FilesPtr& files, const std::string& path, const ImportOptions& options) {
  const std::string where = "HDF5 '" + path + "': ";
  BRICKFMT_ASSIGN_OR_RETURN(Hdf5File file, open_file(*files, path));
  const DatasetListing listing = list_datasets_in(file.file.get());
  BRICKFMT_ASSIGN_OR_RETURN(std::string dpath, choose_dataset(where, listing, options));
  BRICKFMT_ASSIGN_OR_RETURN(Hid dset, open_dataset(where, file.file.get(), dpath, listing));
  const std::string dwhere = where + "dataset '" + dpath + "': ";
  Hid ftype;
  DataType type{};
  brickfmt::VolumeDesc desc;
  BRICKFMT_RETURN_IF_ERROR(describe_dataset(dwhere, dset.get(), ftype, type, desc));
  BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, desc.voxel_bytes()));

  auto& md = desc.metadata;
  auto set = [&](const std::string& k, std::string v) { brickfmt::set_metadata(md, k, std::move(v)); };
  set("source_format", "hdf5");
  set("source_file", base_name(path));
  set("hdf5.dataset", dpath);
  set("hdf5.type", type_text(ftype.get()));
  if (H5Tget_size(ftype.get()) > 1)
    set("original_byte_order", H5Tget_order(ftype.get()) == H5T_ORDER_BE ? "big" : "little");
  BRICKFMT_ASSIGN_OR_RETURN(
      const std::uint64_t chunk_z,
      inspect_storage(dwhere, file.file.get(), dset.get(), brickfmt::product(desc.dims) * H5Tget_size(ftype.get()),
                      file.source->size(), md));
  H5Eclear2(H5E_DEFAULT);
  std::vector<std::string> warnings;
  if (auto sp = find_spacing(file.file.get(), dpath, dset.get(), warnings, dwhere)) {
    desc.spacing = sp->xyz;
    set("spacing_source", sp->source);
    if (sp->micrometres) set("spatial_units", "um");
  }
  record_attributes(dset.get(), md);
  set("hdf5.axes", "x=dimension 2, y=dimension 1, z=dimension 0 (C order)");
  sanitize_geometry(desc);
  BRICKFMT_RETURN_IF_ERROR(apply_header_options(path, options, desc));
  const std::uint64_t block = plan_block_slices(desc, chunk_z, dwhere, warnings);
  return std::unique_ptr<VolumeInput>(
      new Hdf5Input(std::move(desc), std::move(file), std::move(dset), type.memory, block, std::move(warnings), path));
}

}  // namespace brickconv
