// A check of an HDF5 file's heaps, done before HDF5 reads them: its global heap
// collections (the "GCOL" blocks holding variable-length data: strings, dimension
// lists) -- HDF5 1.10's decoder loops forever on a free-space object of size 0, and
// reads past the collection on an object larger than what is left of it -- and its
// local heaps ("HEAP", link names), whose data size HDF5 1.10 allocates as told. Used by
// the HDF5 importer and by the netCDF importer for netCDF-4 files (HDF5 files).
//
//   BRICKFMT_RETURN_IF_ERROR(check_global_heaps(*source, "HDF5 'a.h5'"));
#pragma once

#include <string>

#include "brickfmt/status.hpp"
#include "byte_source.hpp"

namespace brickconv::detail {

// Every collection in the file (found by its signature: they sit anywhere),
// walked object by object as HDF5 walks it, and every local heap's data size
// against the file's. Errors: kCorrupt ("`where`: global heap at byte N: ...",
// "`where`: local heap at byte N claims ..."), kIo. A file without an HDF5 superblock passes (HDF5 refuses it).
// Reads the whole file once, in blocks of 1 MiB. A file on disk over 1 GiB is not scanned
// (the cost of a second read of a large real file): such a file, damaged or hostile, is read
// by HDF5 unchecked, as every HDF5 tool reads it. One in memory always is. A chance
// signature in a dataset's bytes is passed over: a collection must fit in the file, and a
// local heap is refused only when its data segment's address lies inside the file.
brickfmt::Status check_global_heaps(const ByteSource& source, const std::string& where);

}  // namespace brickconv::detail
