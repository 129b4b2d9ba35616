// Writing the finished file: superblock, index, then every stored brick in
// disk order (coarsest level first, curve order within a level).
#pragma once

#include "brickfmt/builder.hpp"
#include "builder/brick_stager.hpp"
#include "format/index_codec.hpp"
#include "io/output_file.hpp"

namespace brickfmt::detail {

// Assigns offsets to index.records, writes the file and returns its size.
Result<std::uint64_t> assemble_file(OutputFile& out, IndexContents& index, const BrickStager& stager);

}  // namespace brickfmt::detail
