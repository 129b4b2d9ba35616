#include "reorder_buffer.hpp"

#include <algorithm>
#include <string>

namespace brickcapture {

void ReorderBuffer::cut_out(std::uint64_t begin, std::uint64_t end) {
  auto it = pieces_.lower_bound(begin);
  if (it != pieces_.begin()) --it;
  while (it != pieces_.end() && it->first < end) {
    const std::uint64_t s = it->first, e = s + it->second.size();
    if (e <= begin) {
      ++it;
      continue;
    }
    std::vector<std::byte> bytes = std::move(it->second);
    it = pieces_.erase(it);
    held_ -= bytes.size();
    if (s < begin) {  // keep the part before
      std::vector<std::byte> head(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(begin - s));
      held_ += head.size();
      pieces_.emplace(s, std::move(head));
    }
    if (e > end) {  // and the part after
      std::vector<std::byte> tail(bytes.begin() + static_cast<std::ptrdiff_t>(end - s), bytes.end());
      held_ += tail.size();
      it = pieces_.emplace(end, std::move(tail)).first;
      ++it;
    }
  }
}

brickfmt::Status ReorderBuffer::drain(const Sink& sink) {
  while (!pieces_.empty() && pieces_.begin()->first == next_) {
    std::vector<std::byte> bytes = std::move(pieces_.begin()->second);
    pieces_.erase(pieces_.begin());
    held_ -= bytes.size();
    BRICKFMT_RETURN_IF_ERROR(sink(bytes.data(), bytes.size()));
    next_ += bytes.size();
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
    BRICKFMT_RETURN_IF_ERROR(sink(data, end - begin));
    next_ = end;
    return drain(sink);
  }
  if (held_ + (end - begin) > limit_) {
    return brickfmt::unsupported(
        "a write at voxel byte " + std::to_string(begin) + " is " + std::to_string(begin - next_) +
        " bytes ahead of the next contiguous byte " + std::to_string(next_) +
        "; holding it would keep more than reorder=" + std::to_string(limit_) + " bytes out of order");
  }
  pieces_.emplace(begin, std::vector<std::byte>(data, data + (end - begin)));
  held_ += end - begin;
  return brickfmt::Status::ok();
}

}  // namespace brickcapture
