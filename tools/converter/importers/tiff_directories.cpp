#include "tiff_directories.hpp"

#include <set>

#include "importer_common.hpp"

namespace brickconv::detail {

namespace {

std::uint64_t load(const std::byte* p, std::size_t n, bool big_endian) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto b = std::to_integer<std::uint64_t>(p[big_endian ? i : n - 1 - i]);
    v = (v << 8) | b;
  }
  return v;
}

}  // namespace

brickfmt::Result<std::uint64_t> count_tiff_directories(const ByteSource& file) {
  const std::string where = "TIFF '" + file.name() + "': ";
  std::byte h[16] = {};
  if (file.size() < 8) return brickfmt::corrupt(where + "shorter than a TIFF header");
  BRICKFMT_RETURN_IF_ERROR(file.read_exact(0, std::span(h).first(8)));
  const bool big_endian = h[0] == std::byte{'M'};
  if (h[0] != h[1] || (h[0] != std::byte{'I'} && !big_endian))
    return brickfmt::corrupt(where + "no TIFF byte order mark");
  const std::uint64_t magic = load(h + 2, 2, big_endian);
  if (magic != 42 && magic != 43) return brickfmt::corrupt(where + "TIFF magic " + std::to_string(magic));
  const bool big_tiff = magic == 43;
  const std::size_t count_bytes = big_tiff ? 8 : 2, entry_bytes = big_tiff ? 20 : 12, offset_bytes = big_tiff ? 8 : 4;
  std::uint64_t offset = 0;
  if (big_tiff) {
    if (file.size() < 16) return brickfmt::corrupt(where + "shorter than a BigTIFF header");
    BRICKFMT_RETURN_IF_ERROR(file.read_exact(8, std::span(h).subspan(8, 8)));
    offset = load(h + 8, 8, big_endian);
  } else {
    offset = load(h + 4, 4, big_endian);
  }
  std::set<std::uint64_t> seen;
  std::uint64_t directories = 0;
  while (offset != 0) {
    if (!seen.insert(offset).second)
      return brickfmt::corrupt(where + "directory chain loops back to byte " + std::to_string(offset));
    if (seen.size() > kMaxDataFiles)
      return brickfmt::corrupt(where + "more than " + std::to_string(kMaxDataFiles) + " directories");
    const std::uint64_t size = file.size();
    if (offset > size || size - offset < count_bytes)
      return brickfmt::corrupt(where + "directory " + std::to_string(directories + 1) + " at byte " +
                               std::to_string(offset) + " lies past the end of the file (" + std::to_string(size) +
                               " bytes): the file is truncated");
    std::byte b[8];
    BRICKFMT_RETURN_IF_ERROR(file.read_exact(offset, std::span(b).first(count_bytes)));
    const std::uint64_t entries = load(b, count_bytes, big_endian);
    const std::uint64_t next_at = offset + count_bytes;
    if (entries > (size - next_at) / entry_bytes || size - next_at - entries * entry_bytes < offset_bytes)
      return brickfmt::corrupt(where + "directory " + std::to_string(directories + 1) + " at byte " +
                               std::to_string(offset) + " (" + std::to_string(entries) +
                               " entries) runs past the end of the file (" + std::to_string(size) +
                               " bytes): the file is truncated");
    BRICKFMT_RETURN_IF_ERROR(file.read_exact(next_at + entries * entry_bytes, std::span(b).first(offset_bytes)));
    offset = load(b, offset_bytes, big_endian);
    ++directories;
  }
  return directories;
}

}  // namespace brickconv::detail
