// The list of importers and format detection. Detection order:
//   1. an explicit --format name wins;
//   2. "synth:..." names a generated volume;
//   3. each header format's probe sees the path and the file's first 4096 bytes;
//   4. nothing recognised: raw, if --dims or --type describe it; else an error.
// A recognised header plus --dims/--type is not silently turned into raw: the
// importer checks the flags against its header (give --format raw to force raw).
#include <array>

#include "data_source.hpp"
#include "importers.hpp"

namespace brickconv {

namespace {
constexpr std::size_t kProbeBytes = 4096;

// Sized by its initialiser, so adding an importer is a one-line change.
constexpr auto kImporters = std::to_array<ImporterInfo>({
    {"synthetic", probe_synthetic, open_synthetic},
    {"nrrd", probe_nrrd, open_nrrd},
    {"metaimage", probe_metaimage, open_metaimage},
    {"nifti", probe_nifti, open_nifti},
    {"netcdf", probe_netcdf, open_netcdf},  // before hdf5: netCDF-4 files are HDF5 files
    {"hdf5", probe_hdf5, open_hdf5},
    {"dicom", probe_dicom, open_dicom},  // before imagestack: both read directories
    {"imagestack", probe_imagestack, open_imagestack},
    {"raw", probe_raw, open_raw},
});

const ImporterInfo& importer_named(std::string_view name) {
  for (const auto& i : kImporters) {
    if (i.name == name) return i;
  }
  return kImporters.back();  // unreachable for the names used below
}

// Importers that read a set of files: a directory, a glob pattern, or several inputs.
bool reads_file_sets(std::string_view name) { return name == "imagestack" || name == "dicom"; }

std::string known_names() {
  std::string s;
  for (const auto& i : kImporters) s += (s.empty() ? "" : ", ") + std::string(i.name);
  return s;
}

// Third-party code under an importer may throw (std::bad_alloc, filesystem);
// the plugin boundary turns that into an error value.
OpenResult open_guarded(const ImporterInfo& info, const std::string& path, const ImportOptions& options) {
  if (!options.more_inputs.empty() && !reads_file_sets(info.name))
    return brickfmt::invalid_argument("several inputs given ('" + path + "', '" + options.more_inputs[0] +
                                      "', ...) but " + std::string(info.name) + " reads one");
  if ((options.variable || options.dataset || options.time_index) && info.name != "netcdf" && info.name != "hdf5")
    return brickfmt::invalid_argument("--variable, --dataset and --time apply to netCDF and HDF5 input, but '" + path +
                                      "' is read as " + std::string(info.name));
  try {
    return info.open(path, options);
  } catch (const std::bad_alloc&) {
    return brickfmt::out_of_memory("opening '" + path + "' as " + std::string(info.name) + ": out of memory");
  } catch (const std::exception& e) {
    return brickfmt::internal_error("opening '" + path + "' as " + std::string(info.name) + ": " + e.what());
  }
}
}  // namespace

std::span<const ImporterInfo> importers() { return kImporters; }

OpenResult open_volume(const std::string& path, std::string_view format, const ImportOptions& options) {
  if (!format.empty()) {
    for (const auto& info : kImporters) {
      if (info.name == format) return open_guarded(info, path, options);
    }
    return brickfmt::invalid_argument("unknown --format '" + std::string(format) + "' (known: " + known_names() + ")");
  }
  if (probe_synthetic(path, {})) return open_guarded(kImporters[0], path, options);
  // A directory or a glob pattern is no file to read a head from.
  for (const auto& info : kImporters) {
    if (reads_file_sets(info.name) && info.probe(path, {})) return open_guarded(info, path, options);
  }

  auto head = detail::read_file_head(path, kProbeBytes);
  if (!head) return head.status();
  const auto bytes = std::as_bytes(std::span<const char>(head->data(), head->size()));
  for (const auto& info : kImporters) {
    if (info.name != "raw" && info.name != "synthetic" && info.probe(path, bytes))
      return open_guarded(info, path, options);
  }
  if (options.dims || options.type) return open_guarded(importer_named("raw"), path, options);
  return brickfmt::unsupported(
      "'" + path +
      "': format not recognised (tried nrrd, metaimage, nifti, netcdf, hdf5, dicom, imagestack); for headerless data "
      "give --dims X,Y,Z --type T, or name the format with --format (" +
      known_names() + ")");
}

}  // namespace brickconv
