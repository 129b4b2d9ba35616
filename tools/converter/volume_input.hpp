// The importer plugin contract (in the spirit of OpenImageIO's ImageInput):
// probe a file's first bytes, open it into a SlabSource. Importers never see
// brick size, codec or layout; they know the format only through SlabSource.
// They read every byte through the byte-source seam (byte_source.hpp), so any
// importer opens from memory as well as from disk:
//
//   auto input = brickconv::open_volume("ct.nrrd", "", {});                  // the filesystem
//   auto files = std::make_shared<brickconv::MemoryFiles>();
//   files->add("ct.nrrd", bytes);
//   auto same = brickconv::open_volume(files, "ct.nrrd", "", {});            // the same, from memory
//   auto fuzzed = brickconv::open_volume_in_memory("nrrd", data, {});        // one blob, one format
//   if (fuzzed) (void)brickconv::read_every_slab(**fuzzed, 64 << 20);
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "brickfmt/slab_source.hpp"
#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"
#include "byte_source.hpp"

namespace brickconv {

// Options from the command line that an importer may need (raw has no header,
// so it needs all of them; others use what their header lacks or let the user
// override what it says).
struct ImportOptions {
  std::optional<brickfmt::Vec3u> dims;
  std::optional<brickfmt::VoxelType> type;
  std::optional<std::uint32_t> components;
  std::optional<bool> big_endian;       // --endian big|little
  std::optional<std::uint64_t> offset;  // header bytes to skip (raw)
  std::optional<brickfmt::Vec3d> spacing;
  // Threads an importer may use inside read_slab (the synthetic generators do);
  // 0 = one per hardware thread.
  std::uint32_t threads = 0;
  // NetCDF --variable / HDF5 --dataset (default: the only 3-D one in the file),
  // --time (the step of a 4-D netCDF variable) and --rescale (apply netCDF
  // scale_factor/add_offset, storing floats; default: record them only).
  std::optional<std::string> variable;
  std::optional<std::string> dataset;
  std::optional<std::uint64_t> time_index;
  bool rescale = false;
  // Positional inputs after the first: more slice files of an image stack, or
  // more files (or directories) of a DICOM collection.
  std::vector<std::string> more_inputs;
  // DICOM --series: the Series Instance UID, or the series' number N (1-based)
  // in the listing the importer gives; empty = the largest series. DICOM also
  // honours `rescale` (store stored x slope + intercept in the smallest exact type).
  std::string series;
  // DICOM --allow-missing-slices: convert a series even though files that may
  // hold its slices cannot be read, or its positions show whole slices missing
  // (default: an error, since a CT or MR with a slice left out is not the anatomy).
  bool allow_missing_slices = false;
};

class VolumeInput : public brickfmt::SlabSource {
 public:
  // "raw", "nrrd", "metaimage", "nifti", "synthetic", "netcdf", "hdf5", "imagestack", "dicom".
  virtual std::string_view format_name() const = 0;
  // What the user should know that is not an error (e.g. a non-uniform axis
  // stored with its mean spacing); brick-convert prints each line. Default: none.
  virtual std::vector<std::string> warnings() const { return {}; }
};

using OpenResult = brickfmt::Result<std::unique_ptr<VolumeInput>>;
// True when the importer recognises `path` from its name and/or first bytes
// (an empty head: a directory or a pattern, asked before any head is read).
using ProbeFunction = bool(const InputFiles& files, const std::string& path, std::span<const std::byte> head);
// Validates the whole header before it allocates anything sized by it;
// returns an error value, never throws.
using OpenFunction = OpenResult(const FilesPtr& files, const std::string& path, const ImportOptions& options);

// The options beyond a volume's description that an importer takes; the
// registry refuses the others (a flag the format cannot honour is an error,
// not silently ignored).
struct ImporterTakes {
  bool variable = false;              // --variable
  bool dataset = false;               // --dataset
  bool time = false;                  // --time
  bool rescale = false;               // --rescale
  bool series = false;                // --series
  bool allow_missing_slices = false;  // --allow-missing-slices
  bool more_inputs = false;           // several inputs: a set of files
};

struct ImporterInfo {
  std::string_view name;  // as given to --format
  ProbeFunction* probe;
  OpenFunction* open;
  // Reads a set of files (a directory, a glob pattern): probed before a head is read.
  bool reads_file_sets = false;
  // Found by probing a file's head; false: only named (--format), or by the registry's own rule.
  bool probed = true;
  ImporterTakes takes;
  std::string_view extension;  // the usual file name ending (open_volume_in_memory names its file by it)
};

// Every importer, listed explicitly (no static registration).
std::span<const ImporterInfo> importers();
// The importer of that --format name, or null.
const ImporterInfo* find_importer(std::string_view name);

// Picks the importer named by `format` ("" = detect from the file), and opens
// `path` from `files`. Errors: an unknown `format` and options the importer
// does not take are kInvalidArgument; otherwise the importer's own.
OpenResult open_volume(const FilesPtr& files, const std::string& path, std::string_view format,
                       const ImportOptions& options);
// The same, from the filesystem.
OpenResult open_volume(const std::string& path, std::string_view format, const ImportOptions& options);
// One in-memory file read as `format` (a registry name): the single entry
// point through which a fuzzer or a test hands an importer bytes. The file is
// named "input" plus the format's usual extension, so that name-based rules
// (a .nii.gz, a .dcm) apply as they would to a file on disk.
OpenResult open_volume_in_memory(std::string_view format, std::span<const std::byte> bytes,
                                 const ImportOptions& options);

// Reads the whole volume in z order, in slabs of as many slices as fit in
// `max_slab_bytes` (at least one), into one reused buffer; stops at the first
// error. A slice larger than `max_slab_bytes`, or a volume larger than
// `max_volume_bytes`, is refused (kOutOfMemory) before anything is allocated
// or read: a damaged header may claim any size.
brickfmt::Status read_every_slab(brickfmt::SlabSource& source, std::uint64_t max_slab_bytes,
                                 std::uint64_t max_volume_bytes = UINT64_MAX);

}  // namespace brickconv
