// Brick payload codecs and the byte-shuffle filter (library-internal).
//
// The writer runs, per brick: shuffle_bytes (if the record's filter bits say so), then
// compress; the reader runs decompress, then unshuffle_bytes. Every function here is
// thread-safe: codec contexts are thread_local, so TBB workers compress bricks in
// parallel without allocating per call.
//
//   std::vector<std::byte> packed(detail::compress_bound(spec, raw.size()));
//   BRICKFMT_ASSIGN_OR_RETURN(std::size_t n, detail::compress(spec, raw, packed));
//   BRICKFMT_RETURN_IF_ERROR(detail::decompress(spec.id, {packed.data(), n}, raw));
#pragma once

#include <cstddef>
#include <span>
#include <string>

#include "brickfmt/codec.hpp"
#include "brickfmt/status.hpp"

namespace brickfmt::detail {

// The level `spec` means (0 → the codec's default). invalid_argument when the level is
// outside the codec's range (see parse_codec_spec) or the id is unknown.
Result<int> resolve_codec_level(const CodecSpec& spec);

// How refusals name a lossy chain's lossy part: "the zfp codec", "quantize 8".
std::string lossy_part_name(const CodecChain& chain);

// Worst-case compressed size of `raw_size` bytes; a buffer of this size never overflows.
std::size_t compress_bound(const CodecSpec& spec, std::size_t raw_size);

// Compresses `in` into `out` and returns the compressed size.
// invalid_argument: out.size() < compress_bound, a bad level, or an input larger than the
// codec can take (lz4: LZ4_MAX_INPUT_SIZE ≈ 1.97 GiB; bzip2: 4 GiB - 1).
// internal_error: the codec library failed although the arguments were valid.
Result<std::size_t> compress(const CodecSpec& spec, std::span<const std::byte> in, std::span<std::byte> out);

// Decodes `in` (untrusted bytes) into exactly out.size() bytes. Never reads or writes
// outside the two spans. corrupt: a malformed stream (with the codec's error text), or one
// that decodes to a size other than out.size(). kNone requires in.size() == out.size().
Status decompress(CodecId id, std::span<const std::byte> in, std::span<std::byte> out);

// Blosc-style byte shuffle: with n = in.size() / elem_size elements, out holds byte 0 of
// every element, then byte 1 of every element, ... Grouping bytes of equal significance
// makes smooth data far more compressible. in.size() % elem_size trailing bytes, if any,
// are copied verbatim to the end of out. elem_size 0 or 1 is a plain copy.
// Requires in.size() == out.size() and non-overlapping spans.
void shuffle_bytes(std::span<const std::byte> in, std::span<std::byte> out, std::size_t elem_size);
// The exact inverse of shuffle_bytes for the same elem_size and size.
void unshuffle_bytes(std::span<const std::byte> in, std::span<std::byte> out, std::size_t elem_size);

}  // namespace brickfmt::detail
