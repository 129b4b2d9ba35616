// The list of importers and format detection. Detection order:
//   1. an explicit --format name wins (an unknown name is an error);
//   2. "synth:..." names a generated volume;
//   3. importers of file sets (DICOM, image stacks) probe a directory or a
//      glob pattern before any head is read;
//   4. each header format's probe sees the path and the file's first 4096 bytes;
//   5. nothing recognised: raw, if --dims or --type describe it; else an error.
// A recognised header plus --dims/--type is not silently turned into raw: the
// importer checks the flags against its header (give --format raw to force
// raw). Options an importer does not take (ImporterTakes) are refused here.
#include <algorithm>
#include <array>
#include <new>

#include "importer_common.hpp"
#include "importers.hpp"

namespace brickconv {

namespace {

constexpr std::size_t kProbeBytes = 4096;

// Sized by its initialiser, so adding an importer is a one-line change.
constexpr auto kImporters = std::to_array<ImporterInfo>({
    {.name = "synthetic", .probe = probe_synthetic, .open = open_synthetic, .probed = false},
    {.name = "nrrd", .probe = probe_nrrd, .open = open_nrrd, .extension = ".nrrd"},
    {.name = "metaimage", .probe = probe_metaimage, .open = open_metaimage, .extension = ".mha"},
    {.name = "nifti", .probe = probe_nifti, .open = open_nifti, .extension = ".nii"},
    // before hdf5: netCDF-4 files are HDF5 files
    {.name = "netcdf",
     .probe = probe_netcdf,
     .open = open_netcdf,
     .takes = {.variable = true, .time = true, .rescale = true},
     .extension = ".nc"},
    {.name = "hdf5", .probe = probe_hdf5, .open = open_hdf5, .takes = {.dataset = true}, .extension = ".h5"},
    // before imagestack: both read directories
    {.name = "dicom",
     .probe = probe_dicom,
     .open = open_dicom,
     .reads_file_sets = true,
     .takes = {.rescale = true, .series = true, .allow_missing_slices = true, .more_inputs = true},
     .extension = ".dcm"},
    {.name = "imagestack",
     .probe = probe_imagestack,
     .open = open_imagestack,
     .reads_file_sets = true,
     .takes = {.more_inputs = true},
     .extension = ".tif"},
    {.name = "raw", .probe = probe_raw, .open = open_raw, .probed = false, .extension = ".raw"},
});

// One option of ImportOptions, and the importers that take it.
struct OptionRule {
  const char* flag;
  bool (*given)(const ImportOptions&);
  bool ImporterTakes::*taken;
  const char* hint;
};

constexpr OptionRule kOptionRules[] = {
    {"--variable", [](const ImportOptions& o) { return o.variable.has_value(); }, &ImporterTakes::variable,
     " (an HDF5 dataset is named with --dataset)"},
    {"--dataset", [](const ImportOptions& o) { return o.dataset.has_value(); }, &ImporterTakes::dataset,
     " (a netCDF variable is named with --variable)"},
    {"--time", [](const ImportOptions& o) { return o.time_index.has_value(); }, &ImporterTakes::time, ""},
    {"--rescale", [](const ImportOptions& o) { return o.rescale; }, &ImporterTakes::rescale, ""},
    {"--series", [](const ImportOptions& o) { return !o.series.empty(); }, &ImporterTakes::series, ""},
    {"--allow-missing-slices", [](const ImportOptions& o) { return o.allow_missing_slices; },
     &ImporterTakes::allow_missing_slices, ""},
};

std::string known_names() {
  std::string s;
  for (const auto& i : kImporters) s += (s.empty() ? "" : ", ") + std::string(i.name);
  return s;
}

// Options the importer does not take are refused, naming those that do.
brickfmt::Status check_options(const ImporterInfo& info, const std::string& path, const ImportOptions& options) {
  if (!options.more_inputs.empty() && !info.takes.more_inputs)
    return brickfmt::invalid_argument("several inputs given ('" + path + "', '" + options.more_inputs[0] +
                                      "', ...) but " + std::string(info.name) + " reads one");
  for (const OptionRule& rule : kOptionRules) {
    if (!rule.given(options) || info.takes.*rule.taken) continue;
    std::string takers;
    for (const auto& i : kImporters) {
      if (i.takes.*rule.taken) takers += (takers.empty() ? "" : " and ") + std::string(i.name);
    }
    return brickfmt::invalid_argument(std::string(rule.flag) + " applies to " + takers + " input, but '" + path +
                                      "' is read as " + std::string(info.name) + rule.hint);
  }
  return brickfmt::Status::ok();
}

// Third-party code under an importer may throw (std::bad_alloc, filesystem);
// the plugin boundary turns that into an error value.
OpenResult open_guarded(const ImporterInfo& info, const FilesPtr& files, const std::string& path,
                        const ImportOptions& options) {
  BRICKFMT_RETURN_IF_ERROR(check_options(info, path, options));
  try {
    return info.open(files, path, options);
  } catch (const std::bad_alloc&) {
    return brickfmt::out_of_memory("opening '" + path + "' as " + std::string(info.name) + ": out of memory");
  } catch (const std::exception& e) {
    return brickfmt::internal_error("opening '" + path + "' as " + std::string(info.name) + ": " + e.what());
  }
}

}  // namespace

std::span<const ImporterInfo> importers() { return kImporters; }

const ImporterInfo* find_importer(std::string_view name) {
  for (const auto& i : kImporters) {
    if (i.name == name) return &i;
  }
  return nullptr;
}

OpenResult open_volume(const FilesPtr& files, const std::string& path, std::string_view format,
                       const ImportOptions& options) {
  if (!format.empty()) {
    const ImporterInfo* info = find_importer(format);
    if (!info)
      return brickfmt::invalid_argument("unknown --format '" + std::string(format) + "' (known: " + known_names() +
                                        ")");
    return open_guarded(*info, files, path, options);
  }
  if (probe_synthetic(*files, path, {})) return open_guarded(*find_importer("synthetic"), files, path, options);
  // A directory or a glob pattern is no file to read a head from.
  for (const auto& info : kImporters) {
    if (info.reads_file_sets && info.probe(*files, path, {})) return open_guarded(info, files, path, options);
  }
  BRICKFMT_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> source, files->open(path));
  BRICKFMT_ASSIGN_OR_RETURN(std::string head, read_head(*source, kProbeBytes));
  const auto bytes = std::as_bytes(std::span<const char>(head.data(), head.size()));
  for (const auto& info : kImporters) {
    if (info.probed && info.probe(*files, path, bytes)) return open_guarded(info, files, path, options);
  }
  if (options.dims || options.type) return open_guarded(*find_importer("raw"), files, path, options);
  std::string probed;
  for (const auto& info : kImporters) {
    if (info.probed) probed += (probed.empty() ? "" : ", ") + std::string(info.name);
  }
  return brickfmt::unsupported("'" + path + "': format not recognised (tried " + probed +
                               "); for headerless data give --dims X,Y,Z --type T, or name the format with --format (" +
                               known_names() + ")");
}

OpenResult open_volume(const std::string& path, std::string_view format, const ImportOptions& options) {
  return open_volume(disk_files(), path, format, options);
}

OpenResult open_volume_in_memory(std::string_view format, std::span<const std::byte> bytes,
                                 const ImportOptions& options) {
  const ImporterInfo* info = find_importer(format);
  if (!info)
    return brickfmt::invalid_argument("unknown format '" + std::string(format) + "' (known: " + known_names() + ")");
  if (info->name == "synthetic")  // a generated volume reads no bytes: they are its name
    return open_volume(disk_files(), std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size()), format,
                       options);
  auto files = std::make_shared<MemoryFiles>();
  const std::string name = "input" + std::string(info->extension);
  files->add(name, bytes);
  return open_volume(files, name, format, options);
}

brickfmt::Status read_every_slab(brickfmt::SlabSource& source, std::uint64_t max_slab_bytes,
                                 std::uint64_t max_volume_bytes) {
  const brickfmt::VolumeDesc& d = source.describe();
  const std::uint64_t slice = d.dims[0] * d.dims[1] * d.voxel_bytes();
  if (slice > max_slab_bytes || d.dims[2] > max_volume_bytes / std::max<std::uint64_t>(slice, 1))
    return brickfmt::out_of_memory("a volume of " + detail::format_dims(d.dims) + " voxels of " +
                                   std::to_string(d.voxel_bytes()) + " bytes is beyond the limits of " +
                                   std::to_string(max_slab_bytes) + " bytes a slab, " +
                                   std::to_string(max_volume_bytes) + " in all");
  const std::uint64_t per_slab = std::max<std::uint64_t>(1, max_slab_bytes / std::max<std::uint64_t>(slice, 1));
  std::vector<std::byte> buf(static_cast<std::size_t>(std::min(per_slab, d.dims[2]) * slice));
  for (std::uint64_t z = 0; z < d.dims[2]; z += per_slab) {
    const std::uint64_t nz = std::min(per_slab, d.dims[2] - z);
    BRICKFMT_RETURN_IF_ERROR(source.read_slab(z, nz, std::span(buf).first(static_cast<std::size_t>(nz * slice))));
  }
  return brickfmt::Status::ok();
}

}  // namespace brickconv
