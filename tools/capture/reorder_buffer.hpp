// Writes at file offsets → the in-order byte stream the streaming writer takes. The
// header before `header` bytes and anything past the volume are dropped; a write at the
// next contiguous byte goes straight on; one ahead of it is held (last writer wins where
// held writes overlap) until the gap is filled, up to `limit` bytes held; a write behind
// it — rewriting bytes already handed on to the builder — is refused, as is holding more.
// Without `keep_bytes` only the ranges are held (the bytes are in a file the sink reads):
// the sink then gets null data for bytes that were held.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "brickfmt/status.hpp"

namespace brickcapture {

class ReorderBuffer {
 public:
  // Takes the next contiguous bytes, voxel bytes [offset, offset + bytes) (data null when
  // they were held without their bytes); an error stops the capture.
  using Sink = std::function<brickfmt::Status(std::uint64_t offset, const std::byte* data, std::size_t bytes)>;

  ReorderBuffer(std::uint64_t header, std::uint64_t volume_bytes, std::uint64_t limit, bool keep_bytes = true)
      : header_(header), volume_(volume_bytes), limit_(limit), keep_bytes_(keep_bytes) {}

  // Errors: kUnsupported (a rewrite of handed-on bytes; more than `limit` held), the sink's.
  brickfmt::Status write(std::uint64_t file_offset, const std::byte* data, std::size_t bytes, const Sink& sink);

  std::uint64_t handed_on() const { return next_; }  // volume bytes given to the sink
  std::uint64_t held() const { return held_; }
  bool complete() const { return next_ == volume_; }

 private:
  brickfmt::Status drain(const Sink& sink);
  void cut_out(std::uint64_t begin, std::uint64_t end);  // drops held bytes in [begin, end)

  struct Piece {
    std::uint64_t length = 0;
    std::vector<std::byte> bytes;  // empty without keep_bytes
  };
  const std::uint64_t header_, volume_, limit_;
  const bool keep_bytes_;
  std::uint64_t next_ = 0, held_ = 0;
  std::map<std::uint64_t, Piece> pieces_;  // volume offset → piece, disjoint
};

}  // namespace brickcapture
