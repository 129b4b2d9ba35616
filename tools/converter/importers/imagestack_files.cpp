#include "imagestack_files.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <string_view>

#include "importer_common.hpp"

namespace brickconv::detail {

// Extensions taken from a directory or recognised by the probe: formats OIIO
// reads that are images (not DICOM, which has its own importer, not Radiance
// .hdr, which NIfTI/Analyze also uses, not camera raw or movies).
constexpr std::array<std::string_view, 27> kImageExtensions{
    ".tif", ".tiff", ".png", ".jpg", ".jpeg", ".jpe", ".bmp", ".dib", ".gif", ".tga", ".webp", ".exr",  ".jp2", ".j2k",
    ".pgm", ".ppm",  ".pbm", ".pnm", ".pfm",  ".sgi", ".rgb", ".bw",  ".psd", ".dpx", ".cin",  ".fits", ".dds"};

bool has_image_extension(const std::string& path) {
  for (auto e : kImageExtensions) {
    if (ends_with_ci(path, e)) return true;
  }
  return false;
}

bool has_glob_chars(const std::string& s) { return s.find_first_of("*?[") != std::string::npos; }

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])), db = std::isdigit(static_cast<unsigned char>(b[j]));
    if (da && db) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::size_t is = i, js = j;  // skip leading zeros
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
      continue;
    }
    const int ca = std::tolower(static_cast<unsigned char>(a[i])), cb = std::tolower(static_cast<unsigned char>(b[j]));
    if (ca != cb) return ca < cb;
    ++i;
    ++j;
  }
  if ((i < a.size()) != (j < b.size())) return j < b.size();
  return a < b;
}

brickfmt::Result<FileList> list_files(const InputFiles& files, const std::string& path, const ImportOptions& options) {
  FileList l;
  if (!options.more_inputs.empty()) {
    l.kind = "list";
    l.files.push_back(path);
    l.files.insert(l.files.end(), options.more_inputs.begin(), options.more_inputs.end());
  } else if (files.kind(path) == EntryKind::kDirectory) {
    l.kind = "directory";
    BRICKFMT_ASSIGN_OR_RETURN(std::vector<std::string> entries, files.list(path, /*recursive=*/false, kMaxDataFiles));
    if (entries.size() > kMaxDataFiles)
      return brickfmt::unsupported("directory '" + path + "' holds more than " + std::to_string(kMaxDataFiles) +
                                   " files");
    for (auto& e : entries) {
      const std::string name = base_name(e);
      if (name.empty() || name[0] == '.') continue;
      if (has_image_extension(name)) {
        l.files.push_back(std::move(e));
      } else {
        l.skipped.push_back(name);
      }
    }
    if (l.files.empty())
      return brickfmt::invalid_argument("directory '" + path + "' holds no image files (.tif, .png, .jpg, ...)");
  } else if (has_glob_chars(path) && files.kind(path) == EntryKind::kMissing) {
    l.kind = "glob";
    l.files = files.glob(path, kMaxDataFiles);
    if (l.files.empty()) return brickfmt::invalid_argument("no files match '" + path + "'");
  } else {
    l.kind = "file";
    l.files.push_back(path);
  }
  if (l.files.size() > kMaxDataFiles)
    return brickfmt::unsupported("'" + path + "': more than " + std::to_string(kMaxDataFiles) + " slice files");
  std::sort(l.files.begin(), l.files.end(), natural_less);
  for (std::size_t i = 1; i < l.files.size(); ++i) {
    if (l.files[i] == l.files[i - 1]) return brickfmt::invalid_argument("'" + l.files[i] + "' is given twice");
  }
  for (const auto& f : l.files) {
    const EntryKind kind = files.kind(f);
    if (kind == EntryKind::kMissing) return brickfmt::io_error("cannot open '" + f + "': no such file");
    if (kind == EntryKind::kDirectory) return brickfmt::invalid_argument("'" + f + "' is a directory, not an image");
  }
  return l;
}

}  // namespace brickconv::detail
