// A TIFF's chain of image directories (IFDs), walked from its header with
// every offset checked against the file. OpenImageIO stops at a directory it
// cannot read as if the file ended there, so a multi-page TIFF cut short would
// silently lose its last pages; the image-stack importer compares the count.
//
//   BRICKFMT_ASSIGN_OR_RETURN(std::uint64_t pages, count_tiff_directories(*source));
#pragma once

#include <cstdint>

#include "brickfmt/status.hpp"
#include "byte_source.hpp"

namespace brickconv::detail {

// Classic TIFF and BigTIFF, either byte order. Errors: kCorrupt (no TIFF
// header, a directory or its next-offset outside the file, a loop), kIo.
brickfmt::Result<std::uint64_t> count_tiff_directories(const ByteSource& file);

}  // namespace brickconv::detail
