// The importer plugin contract (in the spirit of OpenImageIO's ImageInput):
// probe a file's first bytes, open it into a SlabSource. Importers never see
// brick size, codec or layout; they know the format only through SlabSource.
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
};

class VolumeInput : public brickfmt::SlabSource {
 public:
  // "raw", "nrrd", "metaimage", "nifti", "synthetic", "netcdf", "hdf5", "imagestack", "dicom".
  virtual std::string_view format_name() const = 0;
  // What the user should know that is not an error (e.g. a non-uniform axis
  // stored with its mean spacing); brick-convert prints each line. Default: none.
  virtual std::vector<std::string> warnings() const { return {}; }
};

struct ImporterInfo {
  std::string_view name;  // as given to --format
  // True when this importer recognises the file from its name and/or first bytes.
  bool (*probe)(const std::string& path, std::span<const std::byte> head);
  brickfmt::Result<std::unique_ptr<VolumeInput>> (*open)(const std::string& path, const ImportOptions& options);
};

// Every importer, listed explicitly (no static registration).
std::span<const ImporterInfo> importers();

// Picks the importer named by `format` ("" = detect from the file), and opens it.
brickfmt::Result<std::unique_ptr<VolumeInput>> open_volume(const std::string& path, std::string_view format,
                                                           const ImportOptions& options);

}  // namespace brickconv
