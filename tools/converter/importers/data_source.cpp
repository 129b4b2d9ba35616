#include "data_source.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>

#include "importer_common.hpp"
#include "stream_sources.hpp"

namespace brickconv::detail {

using brickfmt::Result;
using brickfmt::Status;

Result<FileHandle> FileHandle::open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return brickfmt::io_error("cannot open '" + path + "': " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || S_ISDIR(st.st_mode)) {
    const std::string why = S_ISDIR(st.st_mode) ? "it is a directory" : std::strerror(errno);
    ::close(fd);
    return brickfmt::io_error("cannot read '" + path + "': " + why);
  }
  FileHandle f;
  f.fd_ = fd;
  f.path_ = path;
  f.size_ = static_cast<std::uint64_t>(st.st_size);
  return f;
}

FileHandle::FileHandle(FileHandle&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), path_(std::move(other.path_)), size_(other.size_) {}

FileHandle& FileHandle::operator=(FileHandle&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
    size_ = other.size_;
  }
  return *this;
}

// A read-only descriptor's close cannot lose data, so its result is not checked.
FileHandle::~FileHandle() {
  if (fd_ >= 0) ::close(fd_);
}

Result<std::size_t> FileHandle::read_some(std::uint64_t offset, std::span<std::byte> out) const {
  for (;;) {
    const ssize_t n = ::pread(fd_, out.data(), out.size(), static_cast<off_t>(offset));
    if (n >= 0) return static_cast<std::size_t>(n);
    if (errno != EINTR)
      return brickfmt::io_error("reading '" + path_ + "' at byte " + std::to_string(offset) + ": " +
                                std::strerror(errno));
  }
}

Status FileHandle::read_exact(std::uint64_t offset, std::span<std::byte> out) const {
  std::size_t done = 0;
  while (done < out.size()) {
    BRICKFMT_ASSIGN_OR_RETURN(std::size_t n, read_some(offset + done, out.subspan(done)));
    if (n == 0)
      return brickfmt::corrupt("'" + path_ + "' ends at byte " + std::to_string(offset + done) +
                               "; data continue to byte " + std::to_string(offset + out.size()));
    done += n;
  }
  return Status::ok();
}

Result<std::string> read_file_head(const std::string& path, std::size_t max_bytes) {
  BRICKFMT_ASSIGN_OR_RETURN(FileHandle f, FileHandle::open(path));
  std::string text(static_cast<std::size_t>(std::min<std::uint64_t>(f.size(), max_bytes)), '\0');
  std::size_t done = 0;
  while (done < text.size()) {
    auto bytes = std::as_writable_bytes(std::span<char>(text)).subspan(done);
    BRICKFMT_ASSIGN_OR_RETURN(std::size_t n, f.read_some(done, bytes));
    if (n == 0) break;  // the file shrank since fstat
    done += n;
  }
  text.resize(done);
  return text;
}

Result<std::string> read_header_text(const std::string& path,
                                     const std::function<std::optional<std::size_t>(std::string_view)>& find_end) {
  // Growing reads keep the scan linear in the header size and the common case
  // (a header of a few hundred bytes before gigabytes of data) one small read.
  for (std::size_t want = 64 << 10;; want *= 2) {
    want = std::min(want, kMaxHeaderBytes);
    BRICKFMT_ASSIGN_OR_RETURN(std::string text, read_file_head(path, want));
    if (auto end = find_end(text)) return text.substr(0, *end);
    if (text.size() < want) return text;  // the whole file is header
    if (want == kMaxHeaderBytes)
      return brickfmt::corrupt("'" + path + "': no end of header within the first " + std::to_string(kMaxHeaderBytes) +
                               " bytes");
  }
}

namespace {

class PlainSource final : public ByteSource {
 public:
  PlainSource(FileHandle file, std::uint64_t start) : file_(std::move(file)), start_(start) {}
  Status read(std::uint64_t pos, std::span<std::byte> out) override { return file_.read_exact(start_ + pos, out); }

 private:
  FileHandle file_;
  std::uint64_t start_;
};

// The file offset just past `lines` newlines counted from `offset`.
Result<std::uint64_t> skip_lines(const FileHandle& f, std::uint64_t offset, std::uint64_t lines) {
  std::vector<std::byte> buf(64 << 10);
  while (lines > 0) {
    BRICKFMT_ASSIGN_OR_RETURN(std::size_t n, f.read_some(offset, buf));
    if (n == 0)
      return brickfmt::corrupt("'" + f.path() + "': line skip runs past the end of the file (" + std::to_string(lines) +
                               " lines left)");
    for (std::size_t i = 0; i < n && lines > 0; ++i) {
      ++offset;
      if (buf[i] == std::byte{'\n'}) --lines;
    }
  }
  return offset;
}

}  // namespace

Result<std::unique_ptr<ByteSource>> open_chunk(const ChunkSpec& spec, std::uint64_t length,
                                               brickfmt::VoxelType text_type) {
  BRICKFMT_ASSIGN_OR_RETURN(FileHandle f, FileHandle::open(spec.path));
  const std::string where = "'" + spec.path + "'";
  if (spec.file_offset > f.size())
    return brickfmt::corrupt(where + " is " + std::to_string(f.size()) + " bytes; its data should start at byte " +
                             std::to_string(spec.file_offset));
  BRICKFMT_ASSIGN_OR_RETURN(std::uint64_t offset, skip_lines(f, spec.file_offset, spec.line_skip));
  switch (spec.encoding) {
    case Encoding::kRaw: {
      if (spec.at_end) {
        if (f.size() < length)
          return brickfmt::corrupt(where + " is " + std::to_string(f.size()) + " bytes; its data alone need " +
                                   std::to_string(length));
        offset = f.size() - length;
      } else {
        offset += spec.decoded_skip;
        if (offset > f.size() || f.size() - offset < length)
          return brickfmt::corrupt(where + " is " + std::to_string(f.size()) + " bytes; expected at least " +
                                   std::to_string(offset + length) + " (" + std::to_string(length) +
                                   " data bytes from byte " + std::to_string(offset) + ")");
      }
      return std::unique_ptr<ByteSource>(new PlainSource(std::move(f), offset));
    }
    case Encoding::kDeflate:
      if (spec.at_end)
        return brickfmt::unsupported(where + ": compressed data cannot be located from the end of the file");
      return make_inflate_source(std::move(f), offset, spec.decoded_skip, length);
    case Encoding::kText:
      if (spec.at_end) return brickfmt::unsupported(where + ": text data cannot be located from the end of the file");
      return make_text_source(std::move(f), offset + spec.decoded_skip, text_type, length);
  }
  return brickfmt::internal_error(where + ": unknown encoding");
}

Result<ChunkedData> ChunkedData::open(std::vector<ChunkSpec> chunks, std::uint64_t chunk_bytes,
                                      brickfmt::VoxelType text_type) {
  if (chunks.empty()) return brickfmt::internal_error("no data chunks");
  ChunkedData d;
  for (std::size_t i = chunks.size(); i-- > 0;) {
    BRICKFMT_ASSIGN_OR_RETURN(d.source_, open_chunk(chunks[i], chunk_bytes, text_type));
  }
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
      BRICKFMT_ASSIGN_OR_RETURN(source_, open_chunk(chunks_[index], chunk_bytes_, text_type_));
      current_ = static_cast<std::size_t>(index);
    }
    BRICKFMT_RETURN_IF_ERROR(source_->read(inner, out.first(n)));
    out = out.subspan(n);
    pos += n;
  }
  return Status::ok();
}

Status read_interleaved_slab(ChunkedData& data, const brickfmt::VolumeDesc& desc, bool swap, std::uint64_t z0,
                             std::uint64_t nz, std::span<std::byte> out) {
  BRICKFMT_RETURN_IF_ERROR(check_slab_request(desc, z0, nz, out.size()));
  const std::uint64_t slice_bytes = desc.dims[0] * desc.dims[1] * desc.voxel_bytes();
  BRICKFMT_RETURN_IF_ERROR(data.read(z0 * slice_bytes, out));
  if (swap) swap_bytes(out, brickfmt::voxel_type_size(desc.type));
  return Status::ok();
}

}  // namespace brickconv::detail
