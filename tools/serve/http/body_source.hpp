// Where a response's bytes come from: memory (the virtual views, JSON) or a
// byte range of an open file (the .brick files and the static web root, read
// with pread so one descriptor serves every connection at once).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace brickserve {

class BodySource {
 public:
  virtual ~BodySource() = default;
  virtual std::uint64_t size() const = 0;
  // Copies [offset, offset + out.size()) into out; false on an I/O error.
  virtual bool read(std::uint64_t offset, std::span<char> out) const = 0;
};

class MemoryBody final : public BodySource {
 public:
  explicit MemoryBody(std::string bytes) : bytes_(std::move(bytes)) {}
  std::uint64_t size() const override { return bytes_.size(); }
  bool read(std::uint64_t offset, std::span<char> out) const override;
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

// An open read-only descriptor, shared: closed when the last user goes.
class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  ~FileDescriptor();
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

class FileBody final : public BodySource {
 public:
  FileBody(std::shared_ptr<const FileDescriptor> fd, std::uint64_t size) : fd_(std::move(fd)), size_(size) {}
  std::uint64_t size() const override { return size_; }
  bool read(std::uint64_t offset, std::span<char> out) const override;

 private:
  std::shared_ptr<const FileDescriptor> fd_;
  std::uint64_t size_;
};

}  // namespace brickserve
