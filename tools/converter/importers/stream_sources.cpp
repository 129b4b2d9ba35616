#include "stream_sources.hpp"

#include <zlib.h>

#include <algorithm>
#include <charconv>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "brickfmt/voxel_dispatch.hpp"
#include "importer_common.hpp"

namespace brickconv::detail {

using brickfmt::Status;
using brickfmt::VoxelType;

namespace {

constexpr std::size_t kInputBlock = 256 << 10;

// Inflates forwards. The z_stream points at itself internally, so the object
// lives on the heap and never moves; zlib state is created on first read.
class InflateStream final : public DecodedStream {
 public:
  InflateStream(std::unique_ptr<ByteSource> file, std::uint64_t start, std::uint64_t skip, std::uint64_t length)
      : file_(std::move(file)), start_(start), skip_(skip), length_(length) {}
  InflateStream(const InflateStream&) = delete;
  InflateStream& operator=(const InflateStream&) = delete;
  ~InflateStream() override {
    if (initialised_) inflateEnd(&zs_);
  }

  Status read(std::uint64_t pos, std::span<std::byte> out) override {
    if (pos > length_ || out.size() > length_ - pos)
      return brickfmt::internal_error("inflate read past the data of '" + file_->name() + "'");
    const std::uint64_t target = skip_ + pos;
    if (!initialised_ || target < produced_) BRICKFMT_RETURN_IF_ERROR(restart());
    std::vector<std::byte> scratch;
    while (produced_ < target) {
      scratch.resize(static_cast<std::size_t>(std::min<std::uint64_t>(target - produced_, 1 << 20)));
      BRICKFMT_RETURN_IF_ERROR(inflate_into(scratch));
    }
    BRICKFMT_RETURN_IF_ERROR(inflate_into(out));
    if (produced_ == skip_ + length_) return verify_end();
    return Status::ok();
  }

 private:
  Status restart() {
    if (initialised_) inflateEnd(&zs_);
    zs_ = z_stream{};
    // 15 + 32: a 32 KiB window, zlib or gzip header detected automatically.
    if (inflateInit2(&zs_, 15 + 32) != Z_OK) {
      initialised_ = false;
      return brickfmt::out_of_memory("cannot start zlib for '" + file_->name() + "'");
    }
    initialised_ = true;
    in_.resize(kInputBlock);
    next_read_ = start_;
    eof_ = false;
    member_ended_ = false;
    produced_ = 0;
    return Status::ok();
  }

  // More compressed bytes once zlib has used up the last ones.
  Status refill() {
    if (zs_.avail_in != 0 || eof_) return Status::ok();
    BRICKFMT_ASSIGN_OR_RETURN(std::size_t n, file_->read_some(next_read_, in_));
    next_read_ += n;
    eof_ = n == 0;
    zs_.next_in = reinterpret_cast<Bytef*>(in_.data());
    zs_.avail_in = static_cast<uInt>(n);
    return Status::ok();
  }

  Status truncated() const {
    return brickfmt::corrupt("compressed data in '" + file_->name() + "' end after " + std::to_string(produced_) +
                             " decoded bytes; " + std::to_string(skip_ + length_) +
                             " expected (compressed data from byte " + std::to_string(start_) + ")");
  }

  // After the last data byte, inflates on to the stream's end so that zlib
  // checks the trailer (CRC-32 / Adler-32): damaged data never pass silently.
  // Decoded bytes beyond the data (allowed by NRRD and MetaImage) end the check.
  Status verify_end() {
    std::byte extra[256];
    while (!member_ended_) {
      BRICKFMT_RETURN_IF_ERROR(refill());
      zs_.next_out = reinterpret_cast<Bytef*>(extra);
      zs_.avail_out = sizeof extra;
      const int ret = inflate(&zs_, Z_NO_FLUSH);
      if (zs_.avail_out != sizeof extra) return Status::ok();  // more data than described: ignore them
      if (ret == Z_STREAM_END)
        member_ended_ = true;
      else if (ret == Z_BUF_ERROR && zs_.avail_in == 0 && eof_)
        return truncated_trailer();
      else if (ret != Z_OK && ret != Z_BUF_ERROR)
        return inflate_error(ret);
    }
    return Status::ok();
  }

  Status truncated_trailer() const {
    return brickfmt::corrupt("compressed stream in '" + file_->name() + "' is cut off after its data (no checksum)");
  }

  Status inflate_error(int ret) const {
    return brickfmt::corrupt("cannot inflate '" + file_->name() + "' near compressed byte " +
                             std::to_string(next_read_ - zs_.avail_in) + ": " +
                             (zs_.msg ? zs_.msg : "zlib error " + std::to_string(ret)));
  }

  // Produces exactly out.size() decoded bytes.
  Status inflate_into(std::span<std::byte> out) {
    while (!out.empty()) {
      BRICKFMT_RETURN_IF_ERROR(refill());
      if (member_ended_) {
        // gzip allows several members back to back (pigz, appended .gz files).
        if (zs_.avail_in == 0) return truncated();
        if (zs_.avail_in < 2 || zs_.next_in[0] != 0x1f || zs_.next_in[1] != 0x8b)
          return brickfmt::corrupt("compressed stream in '" + file_->name() + "' ends at byte " +
                                   std::to_string(next_read_ - zs_.avail_in) + " after " + std::to_string(produced_) +
                                   " decoded bytes; " + std::to_string(skip_ + length_) + " expected");
        inflateReset(&zs_);
        member_ended_ = false;
      }
      const std::size_t chunk = std::min<std::size_t>(out.size(), 1u << 30);
      zs_.next_out = reinterpret_cast<Bytef*>(out.data());
      zs_.avail_out = static_cast<uInt>(chunk);
      const int ret = inflate(&zs_, Z_NO_FLUSH);
      const std::size_t got = chunk - zs_.avail_out;
      out = out.subspan(got);
      produced_ += got;
      if (ret == Z_STREAM_END) {
        member_ended_ = true;
      } else if (ret == Z_BUF_ERROR || (ret == Z_OK && got == 0)) {
        if (zs_.avail_in == 0 && eof_) return truncated();
      } else if (ret != Z_OK) {
        return inflate_error(ret);
      }
    }
    return Status::ok();
  }

  std::unique_ptr<ByteSource> file_;
  std::uint64_t start_, skip_, length_;
  z_stream zs_{};
  bool initialised_ = false;
  std::vector<std::byte> in_;
  std::uint64_t next_read_ = 0;  // file offset of the next compressed read
  bool eof_ = false;
  bool member_ended_ = false;
  std::uint64_t produced_ = 0;  // decoded bytes so far, skipped ones included
};

// Parses values forwards; a token is anything between separators.
class TextStream final : public DecodedStream {
 public:
  TextStream(std::unique_ptr<ByteSource> file, std::uint64_t start, VoxelType type, std::uint64_t length)
      : file_(std::move(file)),
        start_(start),
        type_(type),
        elem_(brickfmt::voxel_type_size(type)),
        count_(length / elem_) {}

  Status read(std::uint64_t pos, std::span<std::byte> out) override {
    if (pos % elem_ != 0 || out.size() % elem_ != 0)
      return brickfmt::internal_error("unaligned text read in '" + file_->name() + "'");
    const std::uint64_t first = pos / elem_;
    if (first + out.size() / elem_ > count_)
      return brickfmt::internal_error("text read past the data of '" + file_->name() + "'");
    if (first < parsed_ || buf_.empty()) restart();
    std::byte discard[8];
    while (parsed_ < first) BRICKFMT_RETURN_IF_ERROR(next_value(discard));
    for (std::size_t i = 0; i < out.size(); i += elem_) BRICKFMT_RETURN_IF_ERROR(next_value(out.data() + i));
    return Status::ok();
  }

 private:
  void restart() {
    buf_.resize(64 << 10);
    buf_pos_ = buf_len_ = 0;
    buf_file_offset_ = start_;
    parsed_ = 0;
  }

  // Next byte, or -1 at end of file.
  brickfmt::Result<int> next_char() {
    if (buf_pos_ == buf_len_) {
      buf_file_offset_ += buf_len_;
      BRICKFMT_ASSIGN_OR_RETURN(buf_len_, file_->read_some(buf_file_offset_, buf_));
      buf_pos_ = 0;
      if (buf_len_ == 0) return -1;
    }
    return static_cast<int>(static_cast<unsigned char>(buf_[buf_pos_++]));
  }

  static bool is_separator(int c) { return c == ',' || c == ' ' || (c >= '\t' && c <= '\r'); }

  Status next_value(std::byte* dst) {
    const std::uint64_t at = buf_file_offset_ + buf_pos_;
    std::string tok;
    for (;;) {
      BRICKFMT_ASSIGN_OR_RETURN(int c, next_char());
      if (c < 0) {
        if (!tok.empty()) break;
        return brickfmt::corrupt("text data in '" + file_->name() + "' end after " + std::to_string(parsed_) +
                                 " values; " + std::to_string(count_) + " expected");
      }
      if (is_separator(c)) {
        if (tok.empty()) continue;
        break;
      }
      if (tok.size() >= 80)
        return brickfmt::corrupt("text data in '" + file_->name() + "' near byte " + std::to_string(at) +
                                 ": token longer than 80 characters");
      tok += static_cast<char>(c);
    }
    if (!convert(tok, dst))
      return brickfmt::corrupt("text data in '" + file_->name() + "' near byte " + std::to_string(at) + ": '" + tok +
                               "' is not a " + brickfmt::voxel_type_name(type_) + " value");
    ++parsed_;
    return Status::ok();
  }

  template <class T>
  static bool put(T v, std::byte* dst) {
    std::memcpy(dst, &v, sizeof v);
    return true;
  }

  // Integers must fit the type exactly; floats take strtod-style text, and
  // out-of-range magnitudes become +-inf as a writer would have stored them.
  bool convert(std::string_view tok, std::byte* dst) const {
    return brickfmt::visit_voxel_type(type_, [&](auto tag) {
      using T = decltype(tag);
      if constexpr (std::is_floating_point_v<T>) {
        auto v = parse_double(tok);
        if (!v) {
          const std::string s(tok);
          char* end = nullptr;
          const double d = std::strtod(s.c_str(), &end);
          if (end != s.c_str() + s.size()) return false;
          v = d;
        }
        return put(static_cast<T>(*v), dst);
      } else if constexpr (std::numeric_limits<T>::is_signed) {
        auto v = parse_int(tok);
        return v && *v >= std::numeric_limits<T>::min() && *v <= std::numeric_limits<T>::max() &&
               put(static_cast<T>(*v), dst);
      } else {
        auto v = parse_uint(tok);
        return v && *v <= std::numeric_limits<T>::max() && put(static_cast<T>(*v), dst);
      }
    });
  }

  std::unique_ptr<ByteSource> file_;
  std::uint64_t start_;
  VoxelType type_;
  std::size_t elem_;
  std::uint64_t count_;
  std::vector<std::byte> buf_;
  std::size_t buf_pos_ = 0, buf_len_ = 0;
  std::uint64_t buf_file_offset_ = 0;
  std::uint64_t parsed_ = 0;
};

}  // namespace

std::unique_ptr<DecodedStream> make_inflate_stream(std::unique_ptr<ByteSource> file, std::uint64_t start,
                                                   std::uint64_t skip, std::uint64_t length) {
  return std::make_unique<InflateStream>(std::move(file), start, skip, length);
}

std::unique_ptr<DecodedStream> make_text_stream(std::unique_ptr<ByteSource> file, std::uint64_t start, VoxelType type,
                                                std::uint64_t length) {
  return std::make_unique<TextStream>(std::move(file), start, type, length);
}

}  // namespace brickconv::detail
