// Writing the finished file: superblock, index, then every stored brick in
// disk order (coarsest level first, curve order within a level).
#pragma once

#include <functional>

#include "brickfmt/builder.hpp"
#include "builder/brick_stager.hpp"
#include "format/index_codec.hpp"
#include "io/output_file.hpp"

namespace brickfmt::detail {

// Assigns offsets to index.records, writes the file and returns its size. `keep_going`
// (bytes written so far) is asked every 64 MiB; false stops with kCancelled.
Result<std::uint64_t> assemble_file(OutputFile& out, IndexContents& index, const BrickStager& stager,
                                    const std::function<bool(std::uint64_t)>& keep_going);
// flush, close and rename (OutputFile::commit); a failed write names the part of the file it was in.
Status commit_file(OutputFile& out, const IndexContents& index, bool sync);
// An I/O error of `out` with the part of the file it hit ("while writing the stored bytes of
// level 0 brick (3,1,2): ..."): the superblock and index, the padding or a brick's payload.
Status name_write_failure(const Status& s, const OutputFile& out, const IndexContents& index);

}  // namespace brickfmt::detail
