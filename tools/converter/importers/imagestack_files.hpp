// The files of an image stack: a directory's images (by extension; other
// files are skipped and named), a glob pattern's matches, a list of files, or
// one file; sorted by the natural order of the numbers in their names.
//
//   BRICKFMT_ASSIGN_OR_RETURN(FileList list, list_files(*files, "slices/img_*.tif", options));
#pragma once

#include <string>
#include <vector>

#include "brickfmt/status.hpp"
#include "byte_source.hpp"
#include "volume_input.hpp"

namespace brickconv::detail {

// Extensions taken from a directory or recognised by the probe.
bool has_image_extension(const std::string& path);
bool has_glob_chars(const std::string& s);

// Digit runs compare as numbers (s2 < s10), other characters case-insensitively;
// ties fall back to the plain byte order so the order is total.
bool natural_less(const std::string& a, const std::string& b);

struct FileList {
  std::vector<std::string> files;
  std::vector<std::string> skipped;  // directory entries that are not images
  std::string kind;                  // "directory", "glob", "list", "file"
};

// Errors: kIo (a listed file is missing, a directory cannot be listed),
// kInvalidArgument (no images, a file given twice, a directory given as a
// slice), kUnsupported (more than kMaxDataFiles files).
brickfmt::Result<FileList> list_files(const InputFiles& files, const std::string& path, const ImportOptions& options);

}  // namespace brickconv::detail
