#include "data_source.hpp"

#include <algorithm>
#include <utility>

#include "importer_common.hpp"
#include "stream_sources.hpp"

namespace brickconv::detail {

using brickfmt::Result;
using brickfmt::Status;

Result<std::string> read_header_text(const ByteSource& source,
                                     const std::function<std::optional<std::size_t>(std::string_view)>& find_end) {
  // Growing reads keep the scan linear in the header size and the common case
  // (a header of a few hundred bytes before gigabytes of data) one small read.
  for (std::size_t want = 64 << 10;; want *= 2) {
    want = std::min(want, kMaxHeaderBytes);
    BRICKFMT_ASSIGN_OR_RETURN(std::string text, read_head(source, want));
    if (auto end = find_end(text)) return text.substr(0, *end);
    if (text.size() < want) return text;  // the whole file is header
    if (want == kMaxHeaderBytes)
      return brickfmt::corrupt("'" + source.name() + "': no end of header within the first " +
                               std::to_string(kMaxHeaderBytes) + " bytes");
  }
}

namespace {

class PlainStream final : public DecodedStream {
 public:
  PlainStream(std::unique_ptr<ByteSource> file, std::uint64_t start) : file_(std::move(file)), start_(start) {}
  Status read(std::uint64_t pos, std::span<std::byte> out) override { return file_->read_exact(start_ + pos, out); }

 private:
  std::unique_ptr<ByteSource> file_;
  std::uint64_t start_;
};

// The offset just past `lines` newlines counted from `offset`.
Result<std::uint64_t> skip_lines(const ByteSource& f, std::uint64_t offset, std::uint64_t lines) {
  std::vector<std::byte> buf(64 << 10);
  while (lines > 0) {
    BRICKFMT_ASSIGN_OR_RETURN(std::size_t n, f.read_some(offset, buf));
    if (n == 0)
      return brickfmt::corrupt("'" + f.name() + "': line skip runs past the end of the file (" + std::to_string(lines) +
                               " lines left)");
    for (std::size_t i = 0; i < n && lines > 0; ++i) {
      ++offset;
      if (buf[i] == std::byte{'\n'}) --lines;
    }
  }
  return offset;
}

// Where a raw chunk's `length` bytes start, checked against the file's size.
Result<std::uint64_t> locate_raw(const ChunkSpec& spec, std::uint64_t size, std::uint64_t offset,
                                 std::uint64_t length) {
  const std::string where = "'" + spec.path + "'";
  if (spec.at_end) {
    if (size < length)
      return brickfmt::corrupt(where + " is " + std::to_string(size) + " bytes; its data alone need " +
                               std::to_string(length));
    return size - length;
  }
  offset += spec.decoded_skip;
  if (offset > size || size - offset < length)
    return brickfmt::corrupt(where + " is " + std::to_string(size) + " bytes; expected at least " +
                             std::to_string(offset + length) + " (" + std::to_string(length) +
                             " data bytes from byte " + std::to_string(offset) + ")");
  return offset;
}

}  // namespace

Result<std::unique_ptr<DecodedStream>> open_chunk(const InputFiles& files, const ChunkSpec& spec, std::uint64_t length,
                                                  brickfmt::VoxelType text_type) {
  BRICKFMT_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> f, files.open(spec.path));
  const std::string where = "'" + spec.path + "'";
  if (spec.file_offset > f->size())
    return brickfmt::corrupt(where + " is " + std::to_string(f->size()) + " bytes; its data should start at byte " +
                             std::to_string(spec.file_offset));
  BRICKFMT_ASSIGN_OR_RETURN(std::uint64_t offset, skip_lines(*f, spec.file_offset, spec.line_skip));
  switch (spec.encoding) {
    case Encoding::kRaw: {
      BRICKFMT_ASSIGN_OR_RETURN(offset, locate_raw(spec, f->size(), offset, length));
      return std::unique_ptr<DecodedStream>(new PlainStream(std::move(f), offset));
    }
    case Encoding::kDeflate:
      if (spec.at_end)
        return brickfmt::unsupported(where + ": compressed data cannot be located from the end of the file");
      return make_inflate_stream(std::move(f), offset, spec.decoded_skip, length);
    case Encoding::kText:
      if (spec.at_end) return brickfmt::unsupported(where + ": text data cannot be located from the end of the file");
      return make_text_stream(std::move(f), offset + spec.decoded_skip, text_type, length);
  }
  return brickfmt::internal_error(where + ": unknown encoding");
}

Result<ChunkedData> ChunkedData::open(FilesPtr files, std::vector<ChunkSpec> chunks, std::uint64_t chunk_bytes,
                                      brickfmt::VoxelType text_type) {
  if (chunks.empty()) return brickfmt::internal_error("no data chunks");
  ChunkedData d;
  for (std::size_t i = chunks.size(); i-- > 0;) {
    BRICKFMT_ASSIGN_OR_RETURN(d.source_, open_chunk(*files, chunks[i], chunk_bytes, text_type));
  }
  d.files_ = std::move(files);
  d.chunks_ = std::move(chunks);
  d.chunk_bytes_ = chunk_bytes;
  d.text_type_ = text_type;
  d.current_ = 0;  // the loop ran backwards, so chunk 0 stays open
  return d;
}

Status ChunkedData::read(std::uint64_t pos, std::span<std::byte> out) {
  while (!out.empty()) {
    const std::uint64_t index = pos / chunk_bytes_;
    if (index >= chunks_.size())
      return brickfmt::invalid_argument("read at byte " + std::to_string(pos) + " past the end of the data");
    const std::uint64_t inner = pos % chunk_bytes_;
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(out.size(), chunk_bytes_ - inner));
    if (!source_ || current_ != index) {
      source_.reset();
      BRICKFMT_ASSIGN_OR_RETURN(source_, open_chunk(*files_, chunks_[index], chunk_bytes_, text_type_));
      current_ = static_cast<std::size_t>(index);
    }
    BRICKFMT_RETURN_IF_ERROR(source_->read(inner, out.first(n)));
    out = out.subspan(n);
    pos += n;
  }
  return Status::ok();
}

}  // namespace brickconv::detail
