#include "reorder_buffer.hpp"

#include <algorithm>
#include <string>

namespace brickcapture {

void ReorderBuffer::cut_out(std::uint64_t begin, std::uint64_t end) {
  auto it = pieces_.lower_bound(begin);
  if (it != pieces_.begin()) --it;
  while (it != pieces_.end() && it->first < end) {
    const std::uint64_t s = it->first, e = s + it->second.length;
    if (e <= begin) {
      ++it;
      continue;
    }
    Piece piece = std::move(it->second);
    it = pieces_.erase(it);
    held_ -= piece.length;
    auto part = [&](std::uint64_t from, std::uint64_t to) {  // [from, to) of the piece, kept
      Piece p;
      p.length = to - from;
      if (!piece.bytes.empty()) {
        p.bytes.assign(piece.bytes.begin() + static_cast<std::ptrdiff_t>(from - s),
                       piece.bytes.begin() + static_cast<std::ptrdiff_t>(to - s));
      }
      held_ += p.length;
      return pieces_.emplace(from, std::move(p)).first;
    };
    if (s < begin) part(s, begin);              // keep the part before
    if (e > end) it = std::next(part(end, e));  // and the part after
  }
}

brickfmt::Status ReorderBuffer::drain(const Sink& sink) {
  while (!pieces_.empty() && pieces_.begin()->first == next_) {
    Piece piece = std::move(pieces_.begin()->second);
    pieces_.erase(pieces_.begin());
    held_ -= piece.length;
    BRICKFMT_RETURN_IF_ERROR(
        sink(next_, piece.bytes.empty() ? nullptr : piece.bytes.data(), static_cast<std::size_t>(piece.length)));
    next_ += piece.length;
  }
  return brickfmt::Status::ok();
}

brickfmt::Status ReorderBuffer::write(std::uint64_t file_offset, const std::byte* data, std::size_t bytes,
                                      const Sink& sink) {
  // The part of [file_offset, file_offset + bytes) that holds voxels.
  std::uint64_t skip = file_offset < header_ ? header_ - file_offset : 0;
  if (skip >= bytes) return brickfmt::Status::ok();
  const std::uint64_t begin = file_offset + skip - header_;
  if (begin >= volume_) return brickfmt::Status::ok();
  const std::uint64_t end = std::min<std::uint64_t>(volume_, begin + (bytes - skip));
  data += skip;
  if (begin < next_) {
    return brickfmt::unsupported("a write rewrote voxel bytes " + std::to_string(begin) + ".." +
                                 std::to_string(std::min(end, next_) - 1) +
                                 " after they had gone to the builder (they are not kept)");
  }
  cut_out(begin, end);  // this write is newer than anything held there
  if (begin == next_) {
    BRICKFMT_RETURN_IF_ERROR(sink(begin, data, end - begin));
    next_ = end;
    return drain(sink);
  }
  if (held_ + (end - begin) > limit_) {
    return brickfmt::unsupported(
        "a write at voxel byte " + std::to_string(begin) + " is " + std::to_string(begin - next_) +
        " bytes ahead of the next contiguous byte " + std::to_string(next_) +
        "; holding it would keep more than reorder=" + std::to_string(limit_) + " bytes out of order");
  }
  Piece p;
  p.length = end - begin;
  if (keep_bytes_) p.bytes.assign(data, data + (end - begin));
  pieces_.emplace(begin, std::move(p));
  held_ += end - begin;
  return brickfmt::Status::ok();
}

}  // namespace brickcapture
