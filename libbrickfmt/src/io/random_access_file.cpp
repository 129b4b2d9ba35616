#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "brickfmt/io.hpp"
#include "core/api_errors.hpp"

namespace brickfmt {
namespace {

class PosixFile final : public RandomAccessFile {
 public:
  PosixFile(int fd, std::uint64_t size, std::string name) : fd_(fd), size_(size), name_(std::move(name)) {}
  ~PosixFile() override { ::close(fd_); }

  Status read_at(std::uint64_t offset, std::span<std::byte> out) const override {
    if (offset > size_ || out.size() > size_ - offset) {
      return corrupt(name_ + ": read of " + std::to_string(out.size()) + " bytes at offset " + std::to_string(offset) +
                     " reaches past the end (" + std::to_string(size_) + " bytes)");
    }
    std::size_t done = 0;
    while (done < out.size()) {
      const ssize_t n = ::pread(fd_, out.data() + done, out.size() - done, static_cast<off_t>(offset + done));
      if (n < 0) {
        if (errno == EINTR) continue;
        return io_error(name_ + ": read at offset " + std::to_string(offset + done) +
                        " failed: " + std::strerror(errno));
      }
      if (n == 0) return corrupt(name_ + ": unexpected end of file at offset " + std::to_string(offset + done));
      done += static_cast<std::size_t>(n);
    }
    return Status::ok();
  }
  std::uint64_t size() const override { return size_; }
  const std::string& name() const override { return name_; }

 private:
  int fd_;
  std::uint64_t size_;
  std::string name_;
};

class MemoryFile final : public RandomAccessFile {
 public:
  MemoryFile(std::vector<std::byte> bytes, std::string name) : bytes_(std::move(bytes)), name_(std::move(name)) {}
  Status read_at(std::uint64_t offset, std::span<std::byte> out) const override {
    if (offset > bytes_.size() || out.size() > bytes_.size() - offset) {
      return corrupt(name_ + ": read of " + std::to_string(out.size()) + " bytes at offset " + std::to_string(offset) +
                     " reaches past the end (" + std::to_string(bytes_.size()) + " bytes)");
    }
    if (!out.empty()) std::memcpy(out.data(), bytes_.data() + offset, out.size());
    return Status::ok();
  }
  std::uint64_t size() const override { return bytes_.size(); }
  const std::string& name() const override { return name_; }

 private:
  std::vector<std::byte> bytes_;
  std::string name_;
};

}  // namespace

Result<std::unique_ptr<RandomAccessFile>> open_random_access_file(const std::string& path) try {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return io_error(path + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    return io_error(path + ": cannot stat: " + std::strerror(e));
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    return io_error(path + ": is a directory");
  }
  return std::unique_ptr<RandomAccessFile>(new PosixFile(fd, static_cast<std::uint64_t>(st.st_size), path));
} catch (...) {
  return detail::status_from_exception("open_random_access_file");
}

std::unique_ptr<RandomAccessFile> make_memory_file(std::vector<std::byte> bytes, std::string name) {
  return std::make_unique<MemoryFile>(std::move(bytes), std::move(name));
}

}  // namespace brickfmt
