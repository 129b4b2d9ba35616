#include "stream/hand_off_queue.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>

namespace brickfmt::detail {
namespace {
double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

HandOffQueue::HandOffQueue(std::uint64_t capacity)
    : max_blocks_(std::max<std::size_t>(2, static_cast<std::size_t>((capacity + kBlockBytes - 1) / kBlockBytes))),
      capacity_(max_blocks_ * kBlockBytes) {}

void HandOffQueue::push(Segment s) {
  if (s.kind == Kind::kData) {
    waiting_ += s.size;
    peak_ = std::max(peak_, waiting_);
  }
  fifo_.push_back(s);
  consumer_cv_.notify_one();
}

void HandOffQueue::push_step_start(std::uint64_t step) {
  std::lock_guard<std::mutex> lock(mutex_);
  push({Kind::kStart, step});
}

void HandOffQueue::push_step_end(std::uint64_t step, bool abandoned) {
  std::lock_guard<std::mutex> lock(mutex_);
  // The block being filled stays the producer's: the next step goes on filling it.
  push({abandoned ? Kind::kAbandon : Kind::kEnd, step});
}

void HandOffQueue::push_copy(std::uint64_t step, const std::byte* data, std::size_t bytes, double* waited) {
  while (bytes > 0) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (shut_down_) return;
    if (open_ && open_->used == kBlockBytes) {
      release(open_);  // full: the producer lets go of it
      open_ = nullptr;
    }
    if (!open_) {
      if (free_.empty() && blocks_.size() >= max_blocks_) {
        const auto t = std::chrono::steady_clock::now();
        producer_cv_.wait(lock, [&] { return shut_down_ || !free_.empty(); });
        if (waited) *waited += seconds_since(t);
        if (shut_down_) return;
      }
      if (free_.empty()) {
        lock.unlock();  // allocate outside the lock: the consumer goes on meanwhile
        auto block = std::make_unique<Block>();
        block->memory.reset(new std::byte[kBlockBytes]);
        lock.lock();
        blocks_.push_back(std::move(block));
        free_.push_back(blocks_.back().get());
      }
      open_ = free_.back();
      free_.pop_back();
      open_->used = 0;
      open_->refs = 1;
    }
    Block* b = open_;
    const std::size_t start = b->used;
    const std::size_t n = std::min(bytes, kBlockBytes - start);
    lock.unlock();
    // The region past `used` is the producer's alone until it is pushed.
    std::memcpy(b->memory.get() + start, data, n);
    lock.lock();
    b->used = start + n;
    ++b->refs;
    push({Kind::kData, step, b->memory.get() + start, n, 0, b});
    data += n;
    bytes -= n;
  }
}

void HandOffQueue::push_borrow(std::uint64_t step, const std::byte* data, std::size_t bytes, double* waited) {
  if (bytes == 0) return;
  bool done = false;
  std::unique_lock<std::mutex> lock(mutex_);
  if (shut_down_) return;
  Segment s{Kind::kData, step, data, bytes};
  s.borrow_done = &done;
  push(s);
  const auto t = std::chrono::steady_clock::now();
  producer_cv_.wait(lock, [&] { return done || shut_down_; });
  if (waited) *waited += seconds_since(t);
  // After a shut-down the consumer is gone: take the segment back so nothing points at `data`.
  if (!done) {
    for (Segment& f : fifo_)
      if (f.borrow_done == &done) f.borrow_done = nullptr, f.data = nullptr, f.size = f.read;
  }
}

void HandOffQueue::push_file(std::uint64_t step, int fd, std::uint64_t offset, std::uint64_t bytes, double* waited) {
  while (bytes > 0) {
    const std::uint64_t n = std::min<std::uint64_t>(bytes, kBlockBytes);
    std::unique_lock<std::mutex> lock(mutex_);
    if (shut_down_) return;
    if (waiting_ + n > capacity_) {  // the worker is that far behind: wait for it
      const auto t = std::chrono::steady_clock::now();
      producer_cv_.wait(lock, [&] { return shut_down_ || waiting_ + n <= capacity_; });
      if (waited) *waited += seconds_since(t);
      if (shut_down_) return;
    }
    Segment s{Kind::kData, step, nullptr, static_cast<std::size_t>(n)};
    s.fd = fd;
    s.offset = offset;
    push(s);
    offset += n;
    bytes -= n;
  }
}

void HandOffQueue::shut_down() {
  std::lock_guard<std::mutex> lock(mutex_);
  shut_down_ = true;
  consumer_cv_.notify_all();
  producer_cv_.notify_all();
}

void HandOffQueue::release(Block* block) {
  if (--block->refs == 0) {
    free_.push_back(block);
    producer_cv_.notify_all();
  }
}

void HandOffQueue::pop_front() {
  Segment& s = fifo_.front();
  if (s.kind == Kind::kData) {
    waiting_ -= s.size;
    if (s.fd >= 0) producer_cv_.notify_all();  // room for more file bytes
    if (s.block) release(s.block);
    if (s.borrow_done) {
      *s.borrow_done = true;
      producer_cv_.notify_all();
    }
  }
  fifo_.pop_front();
}

std::optional<std::uint64_t> HandOffQueue::next_step() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    consumer_cv_.wait(lock, [&] { return shut_down_ || !fifo_.empty(); });
    if (fifo_.empty()) return std::nullopt;  // shut down
    if (fifo_.front().kind == Kind::kStart) {
      const std::uint64_t step = fifo_.front().step;
      pop_front();
      return step;
    }
    pop_front();  // the remains of a step nobody pulls (cannot happen in order, but never stall)
  }
}

HandOffQueue::Pull HandOffQueue::pull(std::uint64_t step, std::span<std::byte> out, std::size_t* filled,
                                      int* read_errno) {
  *filled = 0;
  std::unique_lock<std::mutex> lock(mutex_);
  while (*filled < out.size()) {
    consumer_cv_.wait(lock, [&] { return shut_down_ || !fifo_.empty(); });
    if (fifo_.empty()) return Pull::kShutdown;
    Segment& s = fifo_.front();
    if (s.step != step || s.kind == Kind::kStart) return Pull::kStepEnded;  // a producer bug: never read on
    if (s.kind == Kind::kEnd) return Pull::kStepEnded;
    if (s.kind == Kind::kAbandon) return Pull::kStepAbandoned;
    const std::size_t n = std::min(out.size() - *filled, s.size - s.read);
    if (s.fd >= 0) {
      // A file's bytes: read by this thread, outside the lock (the producer never touches
      // a pushed segment).
      const int fd = s.fd;
      const std::uint64_t at = s.offset + s.read;
      lock.unlock();
      std::size_t got = 0;
      while (got < n) {
        const ssize_t r = ::pread(fd, out.data() + *filled + got, n - got, static_cast<off_t>(at + got));
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) {
          *read_errno = r < 0 ? errno : 0;  // 0: the file is shorter than the bytes put
          lock.lock();
          return Pull::kReadFailed;
        }
        got += static_cast<std::size_t>(r);
      }
      lock.lock();
      *filled += n;
      s.read += n;
      if (s.read == s.size) pop_front();
      continue;
    }
    const std::byte* from = s.data + s.read;
    if (s.borrow_done) {
      // Borrowed bytes are read under the lock: the producer's buffer is valid only while
      // it waits, and a shut-down may end that wait.
      std::memcpy(out.data() + *filled, from, n);
    } else {
      // Copied bytes are the queue's until released: read them without holding the lock.
      lock.unlock();
      std::memcpy(out.data() + *filled, from, n);
      lock.lock();
    }
    *filled += n;
    s.read += n;
    if (s.read == s.size) pop_front();
  }
  return Pull::kFilled;
}

HandOffQueue::Pull HandOffQueue::finish_step(std::uint64_t step) {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    consumer_cv_.wait(lock, [&] { return shut_down_ || !fifo_.empty(); });
    if (fifo_.empty()) return Pull::kShutdown;
    const Segment s = fifo_.front();
    if (s.kind == Kind::kStart) return Pull::kStepEnded;  // (defensive) the next step: leave it
    pop_front();
    if (s.step == step && s.kind == Kind::kEnd) return Pull::kStepEnded;
    if (s.step == step && s.kind == Kind::kAbandon) return Pull::kStepAbandoned;
  }
}

std::uint64_t HandOffQueue::bytes_waiting() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return waiting_;
}

std::uint64_t HandOffQueue::peak_bytes_waiting() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return peak_;
}

}  // namespace brickfmt::detail
