// Holds compressed bricks between encoding (production order) and assembly
// (disk order): in memory up to a byte limit, beyond it in an unnamed spill
// file next to the output. Thread-safe put(); single-threaded reading.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <vector>

#include "brickfmt/status.hpp"
#include "io/output_file.hpp"

namespace brickfmt::detail {

class BrickStager {
 public:
  BrickStager(std::size_t record_count, std::uint64_t memory_limit, std::string spill_directory);

  Status put(std::uint64_t record, std::span<const std::byte> payload);

  struct Location {
    bool in_memory = true;
    const std::byte* data = nullptr;  // in memory
    std::uint64_t spill_offset = 0;   // in the spill file
    std::uint64_t size = 0;
  };
  Location location(std::uint64_t record) const;
  int spill_fd() const { return spill_ ? spill_->fd() : -1; }
  std::uint64_t memory_bytes() const { return memory_used_; }
  std::uint64_t spilled_bytes() const { return spilled_; }

 private:
  static constexpr std::size_t kChunkBytes = std::size_t{4} << 20;
  struct Slot {
    std::uint32_t chunk = 0;  // UINT32_MAX: spilled
    std::uint64_t offset = 0;
    std::uint64_t size = 0;
  };
  mutable std::mutex mutex_;
  std::vector<Slot> slots_;
  std::vector<std::unique_ptr<std::byte[]>> chunks_;
  std::size_t chunk_used_ = kChunkBytes;
  std::size_t chunk_capacity_ = 0;
  std::uint64_t memory_limit_;
  std::uint64_t memory_used_ = 0;
  std::uint64_t spilled_ = 0;
  std::string spill_directory_;
  std::optional<ScratchFile> spill_;
};

}  // namespace brickfmt::detail
