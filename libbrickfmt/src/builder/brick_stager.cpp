#include "builder/brick_stager.hpp"

#include <cstring>

namespace brickfmt::detail {

BrickStager::BrickStager(std::size_t record_count, std::uint64_t memory_limit, std::string spill_directory)
    : slots_(record_count), memory_limit_(memory_limit), spill_directory_(std::move(spill_directory)) {}

Status BrickStager::put(std::uint64_t record, std::span<const std::byte> payload) {
  std::lock_guard<std::mutex> lock(mutex_);
  Slot& s = slots_[record];
  s.size = payload.size();
  const bool fits_chunk = chunk_used_ + payload.size() <= chunk_capacity_;
  const std::uint64_t need = fits_chunk ? 0 : std::max<std::uint64_t>(kChunkBytes, payload.size());
  if (fits_chunk || memory_used_ + need <= memory_limit_) {
    if (!fits_chunk) {
      chunks_.emplace_back(new std::byte[need]);
      chunk_capacity_ = need;
      chunk_used_ = 0;
      memory_used_ += need;
    }
    s.chunk = static_cast<std::uint32_t>(chunks_.size() - 1);
    s.offset = chunk_used_;
    std::memcpy(chunks_.back().get() + chunk_used_, payload.data(), payload.size());
    chunk_used_ += payload.size();
    return Status::ok();
  }
  if (!spill_) {
    BRICKFMT_ASSIGN_OR_RETURN(ScratchFile f, ScratchFile::create(spill_directory_));
    spill_.emplace(std::move(f));
  }
  BRICKFMT_ASSIGN_OR_RETURN(s.offset, spill_->append(payload));
  s.chunk = UINT32_MAX;
  spilled_ += payload.size();
  return Status::ok();
}

BrickStager::Location BrickStager::location(std::uint64_t record) const {
  const Slot& s = slots_[record];
  Location loc;
  loc.size = s.size;
  if (s.chunk == UINT32_MAX) {
    loc.in_memory = false;
    loc.spill_offset = s.offset;
  } else {
    loc.data = chunks_[s.chunk].get() + s.offset;
  }
  return loc;
}

}  // namespace brickfmt::detail
