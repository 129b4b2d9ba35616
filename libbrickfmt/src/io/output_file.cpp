#include "io/output_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <random>

namespace brickfmt::detail {
namespace {

constexpr std::size_t kBufferBytes = std::size_t{8} << 20;

std::string directory_of(const std::string& path) {
  const std::filesystem::path p(path);
  const auto parent = p.parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

std::string sys_error(const std::string& what, const std::string& path) {
  return path + ": " + what + ": " + std::strerror(errno);
}

std::string hidden_temp_name(const std::string& target) {
  const std::filesystem::path p(target);
  std::random_device rd;
  char suffix[32];
  std::snprintf(suffix, sizeof(suffix), "%08x", rd());
  return (p.parent_path() / ("." + p.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" + suffix))
      .string();
}

}  // namespace

Result<OutputFile> OutputFile::create(const std::string& target) {
  OutputFile f;
  f.target_ = target;
  const std::string dir = directory_of(target);
  struct stat st {};
  if (::stat(target.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
    return io_error(target + ": is a directory");
  }
#ifdef O_TMPFILE
  f.fd_ = ::open(dir.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0644);
#endif
  if (f.fd_ < 0) {
    f.temp_path_ = hidden_temp_name(target);
    f.fd_ = ::open(f.temp_path_.c_str(), O_CREAT | O_EXCL | O_RDWR | O_CLOEXEC, 0644);
    if (f.fd_ < 0) return io_error(sys_error("cannot create a file in " + dir, target));
  }
  f.buffer_.reserve(kBufferBytes);
  return f;
}

OutputFile::OutputFile(OutputFile&& o) noexcept
    : target_(std::move(o.target_)),
      temp_path_(std::move(o.temp_path_)),
      fd_(o.fd_),
      position_(o.position_),
      flushed_(o.flushed_),
      buffer_(std::move(o.buffer_)) {
  o.fd_ = -1;
  o.temp_path_.clear();
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!temp_path_.empty()) ::unlink(temp_path_.c_str());
}

Status OutputFile::write_all(const std::byte* data, std::size_t n, std::uint64_t offset) {
  while (n > 0) {
    const ssize_t w = ::pwrite(fd_, data, n, static_cast<off_t>(offset));
    if (w < 0) {
      if (errno == EINTR) continue;
      failed_offset_ = offset;
      return io_error(sys_error("write at offset " + std::to_string(offset) + " failed", target_));
    }
    data += w;
    n -= static_cast<std::size_t>(w);
    offset += static_cast<std::uint64_t>(w);
  }
  return Status::ok();
}

Status OutputFile::write(std::span<const std::byte> bytes) {
  if (buffer_.size() + bytes.size() > kBufferBytes) BRICKFMT_RETURN_IF_ERROR(flush());
  if (bytes.size() >= kBufferBytes) {
    BRICKFMT_RETURN_IF_ERROR(write_all(bytes.data(), bytes.size(), position_));
    position_ += bytes.size();
    flushed_ = position_;
    return Status::ok();
  }
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
  position_ += bytes.size();
  return Status::ok();
}

Status OutputFile::write_at(std::uint64_t offset, std::span<const std::byte> bytes) {
  BRICKFMT_RETURN_IF_ERROR(flush());
  return write_all(bytes.data(), bytes.size(), offset);
}

Status OutputFile::flush() {
  if (buffer_.empty()) return Status::ok();
  BRICKFMT_RETURN_IF_ERROR(write_all(buffer_.data(), buffer_.size(), flushed_));
  flushed_ += buffer_.size();
  buffer_.clear();
  return Status::ok();
}

Status OutputFile::copy_from(int fd, std::uint64_t offset, std::uint64_t length) {
  BRICKFMT_RETURN_IF_ERROR(flush());
  loff_t in = static_cast<loff_t>(offset);
  loff_t out = static_cast<loff_t>(position_);
  while (length > 0) {
    const ssize_t n = ::copy_file_range(fd, &in, fd_, &out, length, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == ENOSPC || errno == EIO || errno == EDQUOT || errno == EFBIG)) {
      failed_offset_ = static_cast<std::uint64_t>(out);
      return io_error(sys_error("write at offset " + std::to_string(out) + " failed", target_));
    }
    if (n <= 0) {
      // Not supported across these filesystems: copy through a buffer.
      std::vector<std::byte> tmp(std::min<std::uint64_t>(length, kBufferBytes));
      while (length > 0) {
        const std::size_t chunk = static_cast<std::size_t>(std::min<std::uint64_t>(length, tmp.size()));
        const ssize_t r = ::pread(fd, tmp.data(), chunk, in);
        if (r <= 0) {
          if (r < 0 && errno == EINTR) continue;
          failed_offset_ = static_cast<std::uint64_t>(out);
          return io_error(sys_error("reading the spill file at offset " + std::to_string(in) + " failed", target_));
        }
        BRICKFMT_RETURN_IF_ERROR(write_all(tmp.data(), static_cast<std::size_t>(r), static_cast<std::uint64_t>(out)));
        in += r;
        out += r;
        length -= static_cast<std::uint64_t>(r);
      }
      break;
    }
    length -= static_cast<std::uint64_t>(n);
  }
  position_ = static_cast<std::uint64_t>(out);
  flushed_ = position_;
  return Status::ok();
}

Status OutputFile::commit(bool sync) {
  BRICKFMT_RETURN_IF_ERROR(flush());
  if (sync && ::fsync(fd_) != 0) return io_error(sys_error("fsync failed", target_));
  const bool was_unnamed = temp_path_.empty();
  if (was_unnamed) {
    // An unnamed file (O_TMPFILE). Closing a duplicate first reports what close
    // reports (NFS flushes on every close) while the file has no name at all; then
    // it is linked straight to the target when no file has that name, so at no
    // moment does a temporary name exist that a kill could leave behind. linkat
    // cannot replace a file: an existing target gets a hidden name, then rename.
    const int keep = ::dup(fd_);
    if (keep < 0) return io_error(sys_error("cannot duplicate the output descriptor", target_));
    const int first = fd_;
    fd_ = keep;
    if (::close(first) != 0) return io_error(sys_error("close failed (data may not have been written)", target_));
    const std::string proc = "/proc/self/fd/" + std::to_string(fd_);
    if (::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, target_.c_str(), AT_SYMLINK_FOLLOW) != 0) {
      if (errno != EEXIST) return io_error(sys_error("cannot name the finished file", target_));
      temp_path_ = hidden_temp_name(target_);
      if (::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, temp_path_.c_str(), AT_SYMLINK_FOLLOW) != 0) {
        const std::string msg = sys_error("cannot name the finished file", target_);
        temp_path_.clear();
        return io_error(msg);
      }
    }
  }
  const bool named_target = was_unnamed && temp_path_.empty();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const std::string msg = sys_error("close failed (data may not have been written)", target_);
    if (named_target) ::unlink(target_.c_str());  // it was ours, made by this commit
    return io_error(msg);
  }
  if (!temp_path_.empty() && ::rename(temp_path_.c_str(), target_.c_str()) != 0) {
    return io_error(sys_error("cannot rename " + temp_path_ + " onto the target", target_));
  }
  temp_path_.clear();
  if (sync) {
    // The rename itself is durable only once the directory is.
    const int dir = ::open(directory_of(target_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir >= 0) {
      const int rc = ::fsync(dir);
      ::close(dir);
      if (rc != 0) return io_error(sys_error("fsync of the directory failed", target_));
    }
  }
  return Status::ok();
}

Result<ScratchFile> ScratchFile::create(const std::string& directory) {
  ScratchFile f;
#ifdef O_TMPFILE
  f.fd_ = ::open(directory.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
#endif
  f.directory_ = directory;
  if (f.fd_ < 0) {
    std::string templ = directory + "/.brickfmt-spill-XXXXXX";
    f.fd_ = ::mkstemp(templ.data());
    if (f.fd_ < 0) return io_error(sys_error("cannot create a spill file", directory));
    ::unlink(templ.c_str());
  }
  return f;
}

ScratchFile::~ScratchFile() {
  if (fd_ >= 0) ::close(fd_);
}

Result<std::uint64_t> ScratchFile::append(std::span<const std::byte> bytes) {
  const std::uint64_t at = size_;
  const std::byte* p = bytes.data();
  std::size_t n = bytes.size();
  std::uint64_t off = at;
  while (n > 0) {
    const ssize_t w = ::pwrite(fd_, p, n, static_cast<off_t>(off));
    if (w < 0) {
      if (errno == EINTR) continue;
      return io_error(directory_ + ": writing the spill file (compressed bricks beyond the memory budget) at offset " +
                      std::to_string(off) + " failed: " + std::strerror(errno));
    }
    p += w;
    n -= static_cast<std::size_t>(w);
    off += static_cast<std::uint64_t>(w);
  }
  size_ = off;
  return at;
}

Status ScratchFile::read_at(std::uint64_t offset, std::span<std::byte> out) const {
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t r = ::pread(fd_, out.data() + done, out.size() - done, static_cast<off_t>(offset + done));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) {
      return io_error(directory_ + ": reading the spill file at offset " + std::to_string(offset + done) +
                      " failed: " + (r < 0 ? std::strerror(errno) : "unexpected end"));
    }
    done += static_cast<std::size_t>(r);
  }
  return Status::ok();
}

}  // namespace brickfmt::detail
