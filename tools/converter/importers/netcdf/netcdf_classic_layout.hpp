// The header of a netCDF classic-model file (CDF-1, CDF-2, CDF-5), checked by
// the format specification's own rules before NetCDF-C parses it. Two reasons:
// NetCDF-C 4.9 trusts the header's counts (a garbled count crashes nc_open),
// and it zero-fills reads past the end of a truncated file instead of failing;
// the extents computed here turn both into error values.
//
//   BRICKFMT_ASSIGN_OR_RETURN(ClassicLayout layout, check_classic_header(source));
//   if (layout.checked && layout.var_end[varid] > layout.file_size) ... truncated
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "brickfmt/status.hpp"
#include "byte_source.hpp"

namespace brickconv::detail {

struct ClassicLayout {
  bool checked = false;  // false: header beyond what is checked (over 16 MiB)
  std::uint64_t file_size = 0;
  std::vector<std::uint64_t> var_end;  // per variable (header order = varid): one past its last byte
};

// Errors: kIo (unreadable), kCorrupt (anything the specification forbids:
// bad tags, counts past the end of the file, empty or duplicate names, unknown
// types, dimension ids out of range, a record dimension that is not first).
brickfmt::Result<ClassicLayout> check_classic_header(const ByteSource& file);

}  // namespace brickconv::detail
