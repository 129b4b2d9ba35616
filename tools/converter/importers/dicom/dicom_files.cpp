// The files of a DICOM input and their headers: what is read, what is
// skipped (not DICOM, no pixel data), and what is damaged -- a file with the
// DICOM signature or a .dcm/.dicom name that cannot be read, which may be a
// slice of the series being converted (dicom_importer.cpp decides).
#include <algorithm>

#include "dicom_series.hpp"
#include "importer_common.hpp"

namespace brickconv::detail {

using brickfmt::Result;

Result<std::vector<InputFile>> collect_files(const InputFiles& files, const std::string& path,
                                             const ImportOptions& options) {
  std::vector<std::string> inputs{path};
  inputs.insert(inputs.end(), options.more_inputs.begin(), options.more_inputs.end());
  std::vector<InputFile> out;
  for (const std::string& in : inputs) {
    switch (files.kind(in)) {
      case EntryKind::kMissing:
        return brickfmt::io_error("'" + in + "' does not exist");
      case EntryKind::kFile:
        out.push_back({in, true});
        break;
      case EntryKind::kDirectory: {
        BRICKFMT_ASSIGN_OR_RETURN(std::vector<std::string> found, files.list(in, /*recursive=*/true, kMaxDataFiles));
        if (found.size() + out.size() > kMaxDataFiles)
          return brickfmt::unsupported("'" + in + "' holds more than " + std::to_string(kMaxDataFiles) + " files");
        for (auto& f : found) out.push_back({std::move(f), false});
        break;
      }
      case EntryKind::kOther:
        return brickfmt::io_error("'" + in + "' is neither a file nor a directory");
    }
    if (out.size() > kMaxDataFiles)
      return brickfmt::unsupported("more than " + std::to_string(kMaxDataFiles) + " input files");
  }
  return out;
}

namespace {

bool has_dicom_name(const std::string& path) { return ends_with_ci(path, ".dcm") || ends_with_ci(path, ".dicom"); }

}  // namespace

Result<ScannedFiles> scan_files(const InputFiles& files, const std::vector<InputFile>& inputs) {
  ScannedFiles scan;
  for (const InputFile& f : inputs) {
    DicomIdentity seen;
    auto read = read_dicom_header(files, f.path, f.named, &seen);
    if (!read) {
      if (f.named) return read.status();
      scan.damaged.push_back({f.path, read.status().message(), seen});
      continue;
    }
    std::optional<DicomObject>& obj = *read;
    if (!obj && has_dicom_name(f.path)) {
      // Named as DICOM but without the signature: a damaged file (cut short, overwritten), not a stray one.
      scan.damaged.push_back({f.path, "'" + f.path + "': no DICOM signature ('DICM' at byte 128)", seen});
      continue;
    }
    if (!obj || !obj->has_pixel_data) {
      (obj ? scan.no_pixels : scan.not_dicom) += 1;
      if (scan.skipped_example.empty()) scan.skipped_example = f.path;
      if (f.named && inputs.size() == 1 && obj && obj->sop_class_uid == "1.2.840.10008.1.3.10")
        return brickfmt::unsupported("'" + f.path + "' is a DICOMDIR (an index of files): give its directory instead");
      if (f.named && inputs.size() == 1)
        return brickfmt::unsupported(
            "'" + f.path + "': a DICOM object without image pixel data (" +
            (obj && !obj->sop_class_uid.empty() ? "SOP Class " + obj->sop_class_uid : "no Pixel Data") + ")");
      continue;
    }
    scan.objects.push_back(std::move(*obj));
  }
  return scan;
}

}  // namespace brickconv::detail
