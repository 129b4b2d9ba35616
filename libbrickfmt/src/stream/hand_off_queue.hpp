// The bounded hand-off between the threads that put a step's bytes and the stream's
// worker, whose builder pulls them slice by slice in z order. Copied bytes live in
// recycled 1 MiB blocks; bytes of a file are read by the worker itself (pread) when the
// builder needs them; together at most `capacity` bytes wait — a full queue blocks the
// producer (back-pressure). Borrowed bytes are read straight from the caller's buffer
// while the caller waits. Step boundaries travel in the same FIFO as the bytes.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <vector>

namespace brickfmt::detail {

class HandOffQueue {
 public:
  static constexpr std::size_t kBlockBytes = std::size_t{1} << 20;

  explicit HandOffQueue(std::uint64_t capacity);
  HandOffQueue(const HandOffQueue&) = delete;
  HandOffQueue& operator=(const HandOffQueue&) = delete;

  // Producer side; callers serialise these. `waited` accumulates seconds spent blocked.
  void push_step_start(std::uint64_t step);
  void push_copy(std::uint64_t step, const std::byte* data, std::size_t bytes, double* waited);
  void push_borrow(std::uint64_t step, const std::byte* data, std::size_t bytes, double* waited);
  // Bytes [offset, offset + bytes) of the file open as `fd` (which must stay open until
  // they are pulled).
  void push_file(std::uint64_t step, int fd, std::uint64_t offset, std::uint64_t bytes, double* waited);
  void push_step_end(std::uint64_t step, bool abandoned);
  // Wakes both sides for good: pulls return kShutdown, pushes return at once.
  void shut_down();

  // Consumer side (the worker).
  enum class Pull { kFilled, kStepEnded, kStepAbandoned, kShutdown, kReadFailed };
  // The next step that starts (its start marker is consumed), or nullopt after shut_down.
  std::optional<std::uint64_t> next_step();
  // Fills `out` with the step's next bytes; anything but kFilled leaves `*filled` short
  // (kReadFailed: a file's bytes could not be read; `*read_errno` says why).
  Pull pull(std::uint64_t step, std::span<std::byte> out, std::size_t* filled, int* read_errno);
  // Discards the rest of the step up to and including its end marker (waits for it).
  // Returns how it ended: kStepEnded, kStepAbandoned or kShutdown.
  Pull finish_step(std::uint64_t step);

  std::uint64_t bytes_waiting() const;
  std::uint64_t peak_bytes_waiting() const;

 private:
  struct Block {
    std::unique_ptr<std::byte[]> memory;
    std::size_t used = 0;  // bytes the producer has filled
    int refs = 0;          // segments still to be read + 1 while the producer fills it
  };
  enum class Kind { kStart, kData, kEnd, kAbandon };
  struct Segment {
    Kind kind;
    std::uint64_t step;
    const std::byte* data = nullptr;
    std::size_t size = 0;
    std::size_t read = 0;
    Block* block = nullptr;       // copied bytes: the block they live in
    bool* borrow_done = nullptr;  // borrowed bytes: set when read, under the lock
    int fd = -1;                  // a file's bytes: data is null, `offset` is in the file
    std::uint64_t offset = 0;
  };

  void release(Block* block);  // with the lock held
  void pop_front();            // with the lock held: the front segment is done with
  void push(Segment s);        // with the lock held

  mutable std::mutex mutex_;
  std::condition_variable consumer_cv_, producer_cv_;
  std::deque<Segment> fifo_;
  std::vector<std::unique_ptr<Block>> blocks_;
  std::vector<Block*> free_;
  Block* open_ = nullptr;  // the block the producer is filling
  std::size_t max_blocks_;
  std::uint64_t waiting_ = 0, peak_ = 0, capacity_;
  bool shut_down_ = false;
};

}  // namespace brickfmt::detail
