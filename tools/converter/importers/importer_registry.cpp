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

constexpr std::array<ImporterInfo, 5> kImporters{{
    {"synthetic", probe_synthetic, open_synthetic},
    {"nrrd", probe_nrrd, open_nrrd},
    {"metaimage", probe_metaimage, open_metaimage},
    {"nifti", probe_nifti, open_nifti},
    {"raw", probe_raw, open_raw},
}};

std::string known_names() {
  std::string s;
  for (const auto& i : kImporters) s += (s.empty() ? "" : ", ") + std::string(i.name);
  return s;
}

// Third-party code under an importer may throw (std::bad_alloc, filesystem);
// the plugin boundary turns that into an error value.
OpenResult open_guarded(const ImporterInfo& info, const std::string& path, const ImportOptions& options) {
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

  auto head = detail::read_file_head(path, kProbeBytes);
  if (!head) return head.status();
  const auto bytes = std::as_bytes(std::span<const char>(head->data(), head->size()));
  for (const auto& info : kImporters) {
    if (info.name != "raw" && info.name != "synthetic" && info.probe(path, bytes))
      return open_guarded(info, path, options);
  }
  if (options.dims || options.type) return open_guarded(kImporters[4], path, options);
  return brickfmt::unsupported("'" + path +
                               "': format not recognised (tried nrrd, metaimage, nifti); for headerless data "
                               "give --dims X,Y,Z --type T, or name the format with --format (" +
                               known_names() + ")");
}

}  // namespace brickconv
