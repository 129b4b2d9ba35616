// Verifying a whole file: every brick of every level decoded, every checksum
// checked (the index was checked by Reader::open). What brick-inspect --verify
// and the Python package's File.verify() run.
//
//   brickfmt::VerifyReport v = brickfmt::verify_bricks(reader);
//   for (const std::string& p : v.problems) std::cerr << p << "\n";
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "brickfmt/export.hpp"
#include "brickfmt/reader.hpp"

namespace brickfmt {

struct VerifyReport {
  std::uint64_t bricks = 0;           // bricks decoded
  std::uint64_t checked_bytes = 0;    // their stored bytes
  std::vector<std::string> problems;  // one message per failing brick (level, brick, byte offset), sorted
  bool unreadable = false;            // some brick failed with kIo (the file could not be read), not kCorrupt
};

// Called on the calling thread about ten times a second and once at the end: bricks
// done, of `total`, and their stored bytes.
using VerifyProgressCallback = std::function<void(std::uint64_t done, std::uint64_t total, std::uint64_t bytes)>;

// Decodes every brick on `threads` threads (0 = one per hardware thread). Never
// fails: what is wrong with a brick is in `problems`.
BRICKFMT_API VerifyReport verify_bricks(const Reader& reader, unsigned threads = 0,
                                        const VerifyProgressCallback& progress = {});

}  // namespace brickfmt
