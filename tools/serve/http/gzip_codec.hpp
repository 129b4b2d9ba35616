// Gzip (RFC 1952) in memory, through zlib: the HTTP content coding of
// brick-serve's virtual resources and the encoding of the exports' sharded
// and Zarr chunks.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace brickserve {

// `level` 1..9 (zlib's); nullopt if zlib fails.
std::optional<std::string> gzip_compress(std::string_view in, int level);

}  // namespace brickserve
