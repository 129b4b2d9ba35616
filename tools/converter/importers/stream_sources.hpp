// The forward-reading DecodedStreams behind data_source.hpp: a zlib/gzip stream
// inflated on the fly and ASCII numbers parsed on the fly. Both hold O(buffer)
// memory whatever the data size, and never seek backwards unless asked to.
#pragma once

#include <cstdint>
#include <memory>

#include "data_source.hpp"

namespace brickconv::detail {

// Inflates the zlib or gzip stream starting at file byte `start`, skipping the
// first `skip` decoded bytes; the source then holds `length` decoded bytes.
std::unique_ptr<DecodedStream> make_inflate_stream(std::unique_ptr<ByteSource> file, std::uint64_t start,
                                                   std::uint64_t skip, std::uint64_t length);

// Parses numbers from file byte `start` into `type` values (native byte
// order); the source holds `length` bytes, i.e. length / size(type) values.
std::unique_ptr<DecodedStream> make_text_stream(std::unique_ptr<ByteSource> file, std::uint64_t start,
                                                brickfmt::VoxelType type, std::uint64_t length);

}  // namespace brickconv::detail
