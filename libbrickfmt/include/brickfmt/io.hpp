// The I/O seam: everything the library reads goes through RandomAccessFile
// (pread-style, thread-safe), so tests and fuzzers can read from memory.
//
//   BRICKFMT_ASSIGN_OR_RETURN(auto file, brickfmt::open_random_access_file("ct.brick"));
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "brickfmt/export.hpp"
#include "brickfmt/status.hpp"

namespace brickfmt {

class BRICKFMT_API RandomAccessFile {
 public:
  virtual ~RandomAccessFile() = default;
  // Reads exactly out.size() bytes at `offset`. Safe to call from many threads.
  // Errors: kIo (the OS failed), kCorrupt (the range reaches past the end).
  virtual Status read_at(std::uint64_t offset, std::span<std::byte> out) const = 0;
  virtual std::uint64_t size() const = 0;
  // For messages: the path, or "<memory>".
  virtual const std::string& name() const = 0;
};

// Errors: kIo (cannot open or stat; the message carries strerror).
BRICKFMT_API Result<std::unique_ptr<RandomAccessFile>> open_random_access_file(const std::string& path);
BRICKFMT_API std::unique_ptr<RandomAccessFile> make_memory_file(std::vector<std::byte> bytes,
                                                                std::string name = "<memory>");

}  // namespace brickfmt
