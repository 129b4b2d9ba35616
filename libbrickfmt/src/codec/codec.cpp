// Brick payload codecs: lz4, lz4hc, zstd, bzip2 behind one compress/decompress pair.
#include "codec/codec.hpp"

#include <bzlib.h>
#include <lz4.h>
#include <lz4hc.h>
#include <zstd.h>

#include <algorithm>
#include <climits>
#include <cstring>
#include <memory>
#include <string>

namespace brickfmt::detail {
namespace {

// Codec libraries reject null pointers even for empty buffers; empty spans may have one.
std::byte g_empty_byte{};
const char* src_ptr(std::span<const std::byte> s) {
  return reinterpret_cast<const char*>(s.empty() ? &g_empty_byte : s.data());
}
char* dst_ptr(std::span<std::byte> s) { return reinterpret_cast<char*>(s.empty() ? &g_empty_byte : s.data()); }

std::string size_mismatch(const char* codec, std::size_t got, std::size_t expected) {
  return std::string(codec) + ": decoded " + std::to_string(got) + " bytes, expected " + std::to_string(expected);
}

// One context of each kind per thread, created on first use and reused for every brick
// that thread handles: no allocation per call, and no sharing between threads.
struct ZstdCCtxFree {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct ZstdDCtxFree {
  void operator()(ZSTD_DCtx* c) const { ZSTD_freeDCtx(c); }
};

ZSTD_CCtx* thread_cctx() {
  thread_local std::unique_ptr<ZSTD_CCtx, ZstdCCtxFree> ctx(ZSTD_createCCtx());
  return ctx.get();
}
ZSTD_DCtx* thread_dctx() {
  thread_local std::unique_ptr<ZSTD_DCtx, ZstdDCtxFree> ctx(ZSTD_createDCtx());
  return ctx.get();
}
LZ4_stream_t* thread_lz4_state() {
  thread_local auto state = std::make_unique<LZ4_stream_t>();
  return state.get();
}
LZ4_streamHC_t* thread_lz4hc_state() {  // ~256 KiB: too big for the stack
  thread_local auto state = std::make_unique<LZ4_streamHC_t>();
  return state.get();
}

Result<std::size_t> compress_lz4(bool hc, int level, std::span<const std::byte> in, std::span<std::byte> out) {
  if (in.size() > static_cast<std::size_t>(LZ4_MAX_INPUT_SIZE)) {
    return invalid_argument("lz4: input of " + std::to_string(in.size()) + " bytes exceeds LZ4_MAX_INPUT_SIZE (" +
                            std::to_string(LZ4_MAX_INPUT_SIZE) + ")");
  }
  const int src_size = static_cast<int>(in.size());
  const int capacity = static_cast<int>(std::min<std::size_t>(out.size(), INT_MAX));
  const int n =
      hc ? LZ4_compress_HC_extStateHC(thread_lz4hc_state(), src_ptr(in), dst_ptr(out), src_size, capacity, level)
         : LZ4_compress_fast_extState(thread_lz4_state(), src_ptr(in), dst_ptr(out), src_size, capacity,
                                      /*acceleration=*/1);
  if (n <= 0) return internal_error(hc ? "lz4hc: compression failed" : "lz4: compression failed");
  return static_cast<std::size_t>(n);
}

Result<std::size_t> compress_zstd(int level, std::span<const std::byte> in, std::span<std::byte> out) {
  ZSTD_CCtx* ctx = thread_cctx();
  if (ctx == nullptr) return out_of_memory("zstd: cannot create a compression context");
  // ZSTD_compressCCtx writes the content size into the frame header, which decompress
  // checks before decoding anything.
  const std::size_t n = ZSTD_compressCCtx(ctx, dst_ptr(out), out.size(), src_ptr(in), in.size(), level);
  if (ZSTD_isError(n)) return internal_error(std::string("zstd: ") + ZSTD_getErrorName(n));
  return n;
}

Result<std::size_t> compress_bzip2(int level, std::span<const std::byte> in, std::span<std::byte> out) {
  if (in.size() > UINT_MAX) {
    return invalid_argument("bzip2: input of " + std::to_string(in.size()) + " bytes exceeds 4 GiB");
  }
  unsigned int dest_len = static_cast<unsigned int>(std::min<std::size_t>(out.size(), UINT_MAX));
  // libbz2 allocates its block-sorting state per call (its public API has no reusable
  // context); that cost is small next to bzip2's own speed.
  const int rc = BZ2_bzBuffToBuffCompress(dst_ptr(out), &dest_len, const_cast<char*>(src_ptr(in)),
                                          static_cast<unsigned int>(in.size()), level,
                                          /*verbosity=*/0, /*workFactor=*/0);
  if (rc == BZ_MEM_ERROR) return out_of_memory("bzip2: out of memory");
  if (rc != BZ_OK) return internal_error("bzip2: compression failed (error " + std::to_string(rc) + ")");
  return static_cast<std::size_t>(dest_len);
}

Status decompress_lz4(const char* codec, std::span<const std::byte> in, std::span<std::byte> out) {
  if (in.size() > INT_MAX || out.size() > INT_MAX) {
    return corrupt(std::string(codec) + ": block of " + std::to_string(in.size()) + " -> " +
                   std::to_string(out.size()) + " bytes exceeds lz4's 2 GiB limit");
  }
  const int n =
      LZ4_decompress_safe(src_ptr(in), dst_ptr(out), static_cast<int>(in.size()), static_cast<int>(out.size()));
  if (n < 0) {
    // LZ4 reports no error text; -n - 1 is roughly where in the input decoding failed.
    return corrupt(std::string(codec) + ": malformed block (LZ4_decompress_safe returned " + std::to_string(n) + ")");
  }
  if (static_cast<std::size_t>(n) != out.size()) return corrupt(size_mismatch(codec, n, out.size()));
  return Status::ok();
}

Status decompress_zstd(std::span<const std::byte> in, std::span<std::byte> out) {
  const unsigned long long declared = ZSTD_getFrameContentSize(src_ptr(in), in.size());
  if (declared == ZSTD_CONTENTSIZE_ERROR) return corrupt("zstd: not a valid zstd frame");
  // Exactly one frame (spec §8): no skippable or concatenated frames after it.
  const std::size_t frame = ZSTD_findFrameCompressedSize(src_ptr(in), in.size());
  if (ZSTD_isError(frame) || frame != in.size()) {
    return corrupt("zstd: the stored bytes are not exactly one zstd frame");
  }
  if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != out.size()) {
    return corrupt("zstd: frame declares " + std::to_string(declared) + " bytes, expected " +
                   std::to_string(out.size()));
  }
  ZSTD_DCtx* ctx = thread_dctx();
  if (ctx == nullptr) return out_of_memory("zstd: cannot create a decompression context");
  // One-shot decoding straight into `out`: zstd bounds every write by out.size() and
  // allocates no window buffer, whatever window size the (untrusted) header claims.
  const std::size_t n = ZSTD_decompressDCtx(ctx, dst_ptr(out), out.size(), src_ptr(in), in.size());
  if (ZSTD_isError(n)) return corrupt(std::string("zstd: ") + ZSTD_getErrorName(n));
  if (n != out.size()) return corrupt(size_mismatch("zstd", n, out.size()));
  return Status::ok();
}

Status decompress_bzip2(std::span<const std::byte> in, std::span<std::byte> out) {
  if (in.size() > UINT_MAX || out.size() > UINT_MAX) {
    return corrupt("bzip2: block exceeds bzip2's 4 GiB limit");
  }
  // The stream API (rather than BZ2_bzBuffToBuffDecompress) also lets us reject bytes
  // trailing the end-of-stream marker.
  bz_stream strm{};
  if (BZ2_bzDecompressInit(&strm, /*verbosity=*/0, /*small=*/0) != BZ_OK) {
    return out_of_memory("bzip2: cannot create a decompression context");
  }
  strm.next_in = const_cast<char*>(src_ptr(in));
  strm.avail_in = static_cast<unsigned int>(in.size());
  strm.next_out = dst_ptr(out);
  strm.avail_out = static_cast<unsigned int>(out.size());
  const int rc = BZ2_bzDecompress(&strm);
  const std::size_t produced = out.size() - strm.avail_out;
  const unsigned int left_in = strm.avail_in;
  BZ2_bzDecompressEnd(&strm);

  switch (rc) {
    case BZ_STREAM_END:
      if (produced != out.size()) return corrupt(size_mismatch("bzip2", produced, out.size()));
      if (left_in != 0) {
        return corrupt("bzip2: " + std::to_string(left_in) + " bytes after the end of the stream");
      }
      return Status::ok();
    case BZ_OK:  // stopped early: either the output is full or the input ran out
      if (produced == out.size()) {
        return corrupt("bzip2: stream decodes to more than the expected " + std::to_string(out.size()) + " bytes");
      }
      return corrupt("bzip2: truncated stream (decoded " + std::to_string(produced) + " bytes, expected " +
                     std::to_string(out.size()) + ")");
    case BZ_DATA_ERROR:
      return corrupt("bzip2: BZ_DATA_ERROR (data integrity error)");
    case BZ_DATA_ERROR_MAGIC:
      return corrupt("bzip2: BZ_DATA_ERROR_MAGIC (not a bzip2 stream)");
    case BZ_MEM_ERROR:
      return out_of_memory("bzip2: out of memory while decoding");
    default:
      return corrupt("bzip2: decoding failed (error " + std::to_string(rc) + ")");
  }
}

}  // namespace

std::size_t compress_bound(const CodecSpec& spec, std::size_t raw_size) {
  switch (spec.id) {
    case CodecId::kNone:
      return raw_size;
    case CodecId::kLz4:
    case CodecId::kLz4hc:
      // LZ4_COMPRESSBOUND's formula without its int range limit (compress rejects those).
      return raw_size + raw_size / 255 + 16;
    case CodecId::kZstd:
      return ZSTD_compressBound(raw_size);
    case CodecId::kBzip2:
      // bzlib's manual: "1% larger than the uncompressed data, plus six hundred bytes".
      return raw_size + raw_size / 100 + 600;
    case CodecId::kZfp:
      return raw_size;  // zfp codes voxels, not bytes: codec/lossy.hpp
  }
  return raw_size;
}

Result<std::size_t> compress(const CodecSpec& spec, std::span<const std::byte> in, std::span<std::byte> out) {
  BRICKFMT_ASSIGN_OR_RETURN(const int level, resolve_codec_level(spec));
  const std::size_t bound = compress_bound(spec, in.size());
  if (out.size() < bound) {
    return invalid_argument(std::string(codec_name(spec.id)) + ": output buffer of " + std::to_string(out.size()) +
                            " bytes is below compress_bound " + std::to_string(bound));
  }
  switch (spec.id) {
    case CodecId::kNone:
      if (!in.empty()) std::memcpy(out.data(), in.data(), in.size());
      return in.size();
    case CodecId::kLz4:
      return compress_lz4(false, level, in, out);
    case CodecId::kLz4hc:
      return compress_lz4(true, level, in, out);
    case CodecId::kZstd:
      return compress_zstd(level, in, out);
    case CodecId::kBzip2:
      return compress_bzip2(level, in, out);
    case CodecId::kZfp:
      return invalid_argument("zfp codes voxels, not bytes (codec/lossy.hpp: zfp_encode)");
  }
  return invalid_argument("unknown codec id");
}

Status decompress(CodecId id, std::span<const std::byte> in, std::span<std::byte> out) {
  switch (id) {
    case CodecId::kNone:
      if (in.size() != out.size()) return corrupt(size_mismatch("none", in.size(), out.size()));
      if (!in.empty()) std::memcpy(out.data(), in.data(), in.size());
      return Status::ok();
    case CodecId::kLz4:
      return decompress_lz4("lz4", in, out);
    case CodecId::kLz4hc:
      return decompress_lz4("lz4hc", in, out);
    case CodecId::kZstd:
      return decompress_zstd(in, out);
    case CodecId::kBzip2:
      return decompress_bzip2(in, out);
    case CodecId::kZfp:
      return corrupt("zfp codes voxels, not bytes: decode through decode_payload");
  }
  return corrupt("unknown codec id " + std::to_string(static_cast<unsigned>(id)));
}

}  // namespace brickfmt::detail
