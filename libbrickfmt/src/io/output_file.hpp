// Writing a file so that a crash or an error never leaves a partial file under
// the target name: an unnamed temporary in the target's directory (O_TMPFILE,
// else a hidden ".name.tmp-XXXXXX" removed on failure), buffered writes, an
// optional fsync, a checked close, then a rename onto the target.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "brickfmt/status.hpp"

namespace brickfmt::detail {

class OutputFile {
 public:
  // Errors: kIo (directory missing or not writable).
  static Result<OutputFile> create(const std::string& target);
  OutputFile(OutputFile&& other) noexcept;
  OutputFile& operator=(OutputFile&&) = delete;
  ~OutputFile();  // abandons (deletes) the temporary unless commit() succeeded

  Status write(std::span<const std::byte> bytes);                           // appends, buffered
  Status write_at(std::uint64_t offset, std::span<const std::byte> bytes);  // unbuffered, after flush()
  // Appends `length` bytes read from `fd` at `offset` (in-kernel copy when possible).
  Status copy_from(int fd, std::uint64_t offset, std::uint64_t length);
  Status flush();
  std::uint64_t position() const { return position_; }
  // Where the last failed write began (the file offset), for messages that name what it held.
  std::uint64_t failed_offset() const { return failed_offset_; }
  // flush, optional fsync, close (checked), link/rename onto the target.
  Status commit(bool sync);

 private:
  OutputFile() = default;
  Status write_all(const std::byte* data, std::size_t n, std::uint64_t offset);
  std::string target_;
  std::string temp_path_;  // empty when O_TMPFILE is in use
  int fd_ = -1;
  std::uint64_t position_ = 0;
  std::uint64_t flushed_ = 0;
  std::uint64_t failed_offset_ = 0;
  std::vector<std::byte> buffer_;
};

// An unnamed scratch file for spilling (deleted by the OS when closed).
class ScratchFile {
 public:
  static Result<ScratchFile> create(const std::string& directory);
  ScratchFile(ScratchFile&& o) noexcept : fd_(o.fd_), size_(o.size_), directory_(std::move(o.directory_)) {
    o.fd_ = -1;
  }
  ScratchFile& operator=(ScratchFile&&) = delete;
  ~ScratchFile();
  // Appends and returns the offset written at.
  Result<std::uint64_t> append(std::span<const std::byte> bytes);
  int fd() const { return fd_; }
  Status read_at(std::uint64_t offset, std::span<std::byte> out) const;

 private:
  ScratchFile() = default;
  int fd_ = -1;
  std::uint64_t size_ = 0;
  std::string directory_;  // for messages
};

}  // namespace brickfmt::detail
