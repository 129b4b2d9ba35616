// The HDF5 C library, wrapped for the HDF5 importer: identifiers that close
// themselves, the library's error text, type mapping, the listing of a file's
// datasets, and the attributes it reads (text and numbers, spacing).
// Nothing here throws across the C library: callbacks catch everything.
//
//   silence_hdf5();
//   Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
//   DatasetListing all = list_datasets_in(file.get());
#pragma once

#include <hdf5.h>

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "brickfmt/types.hpp"

namespace brickconv::detail {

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
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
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

// Bytes in memory that an HDF5 file is opened from, in place (open_file_image).
struct FileImage {
  void* data = nullptr;
  std::size_t size = 0;
};
// Opens `image` read-only through HDF5's core driver, neither copying, writing
// nor freeing its bytes: what H5LTopen_file_image does with DONT_COPY |
// DONT_RELEASE, without its leak (hdf5_hl 1.10 never frees the user data it
// allocates for those flags: 72 bytes an open). `image` and its bytes must
// outlive the file and every object opened in it. An invalid Hid when HDF5
// cannot open it (hdf5_error() says why).
Hid open_file_image(FileImage& image);

// HDF5 prints its error stack to stderr unless told not to; the importer
// reports errors itself.
void silence_hdf5();
// The library's deepest error description (then clears the stack).
std::string hdf5_error();

struct DataType {
  brickfmt::VoxelType type;
  hid_t memory;  // a predefined little-endian type: never closed
};
// Integers and floats of up to 8 bytes; nullopt for anything else.
std::optional<DataType> map_type(hid_t ftype);
// "int16 big-endian", "float64 little-endian", "compound", ...
std::string type_text(hid_t ftype);

struct DatasetEntry {
  std::string path;
  std::vector<hsize_t> dims;
  bool numeric = false;
  std::string type;
};
// Every dataset reachable by hard links (soft and external links may leave the file).
struct DatasetListing {
  std::vector<DatasetEntry> found;
  std::string error;  // why the walk stopped early ("" = it did not)
};
DatasetListing list_datasets_in(hid_t file);
std::vector<hsize_t> extent_of(hid_t dset);
// "/g/vol (5x6x9 int16 little-endian)".
std::string describe(const DatasetEntry& e);
// The first 20, described, or "none".
std::string list_datasets(const std::vector<DatasetEntry>& v);

// Every text or numeric attribute of `dset` as metadata "hdf5.attr.<name>".
void record_attributes(hid_t dset, brickfmt::Metadata& md);

// Spacing attributes on the dataset, then on each group above it.
struct SpacingFound {
  std::array<double, 3> xyz{1, 1, 1};
  std::string source;
  bool micrometres = false;
};
std::optional<SpacingFound> find_spacing(hid_t file, const std::string& dataset_path, hid_t dset,
                                         std::vector<std::string>& warnings, const std::string& where);

}  // namespace brickconv::detail
