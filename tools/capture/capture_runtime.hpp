// The interposer's state: the configuration, the one streaming writer (opened at the first
// captured file), and the captured files — one Capture per open file description, found
// by file descriptor through a lock-free table so that writes to any other descriptor pay
// one atomic load. Every entry point keeps the program's own result and errno: a capture
// that fails logs why, gives up its step (no .brick) and lets the program's I/O go on.
#pragma once

#include <sys/types.h>
#include <sys/uio.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "brickfmt/stream.h"
#include "capture_config.hpp"
#include "reorder_buffer.hpp"

namespace brickcapture {

class Runtime;

// True in a child made by fork(): its capture is off (the helper threads did not survive).
bool in_forked_child();

class Capture {
 public:
  // `read_fd`: the tee's own read-only descriptor on the raw file, whose bytes the stream
  // reads back itself (nothing is copied on the program's thread); -1: bytes are copied.
  Capture(Runtime& runtime, std::string raw_path, std::string brick_path, bool append, bool passthrough, int read_fd);

  // The hooks' work on a captured descriptor; each returns what the program's call returns
  // (errno set as the C library sets it).
  // write/pwrite (offset null: at the file position) and writev/pwritev.
  ssize_t write_at(int fd, const void* data, std::size_t bytes, const off_t* offset);
  ssize_t writev_at(int fd, const struct iovec* iov, int count, const off_t* offset);
  off_t lseek(int fd, off_t offset, int whence);
  // ftruncate (truncate) or posix_fallocate (0..length): on the file, or on the stand-in's
  // size; either way the size the program set does not count as unseen writes.
  int set_size(int fd, off_t length, bool truncate);
  int close(int fd);  // the last reference finishes the step
  void add_reference() {
    std::lock_guard<std::mutex> l(mutex_);
    ++refs_;
  }
  void fail(const std::string& why);  // gives up the step, logs once
  void mapped_for_writing();          // mmap(PROT_WRITE, MAP_SHARED): writes we cannot see
  bool passthrough() const { return passthrough_; }
  const std::string& raw_path() const { return raw_path_; }
  // At exit with the file still open: finish as if it were closed.
  void finish_at_exit();

 private:
  void fail_locked(const std::string& why) noexcept;  // mutex_ held
  ssize_t write_vector(int fd, const struct iovec* iov, int count, const off_t* offset,
                       const std::function<ssize_t()>& real);
  void feed(std::uint64_t offset, const void* data, std::size_t bytes);  // mutex_ held
  void finish(std::int64_t file_size);                                   // mutex_ held; -1: unknown
  std::uint64_t position_for_write(int fd);                              // mutex_ held

  Runtime& runtime_;
  std::mutex mutex_;
  const std::string raw_path_, brick_path_;
  const bool append_, passthrough_;
  ReorderBuffer reorder_;
  int refs_ = 1;
  bool failed_ = false, finished_ = false, seek_failed_ = false;
  std::uint64_t position_ = 0;  // passthrough=0: the stand-in's file position
  std::uint64_t extent_ = 0;    // one past the highest byte the program wrote
  std::uint64_t sized_ = 0;     // the largest size set by ftruncate/posix_fallocate
  bool have_last_ = false;      // the volume's last byte, held back until close (see capture_runtime.cpp)
  std::byte last_{};
  int read_fd_ = -1;
};

class Runtime {
 public:
  // Null when BRICK_CAPTURE is unset or invalid (said once), in a forked child, or during
  // the runtime's own initialisation on this thread.
  static Runtime* get();

  // The open family. `open_real` performs the program's open (with its own flags) and is
  // used unless the file is captured with passthrough=0. Returns the program's result.
  int open_file(int dirfd, const char* path, int flags, mode_t mode, const std::function<int()>& open_real);
  FILE* open_stream_file(const char* path, const char* mode, const std::function<FILE*()>& fopen_real);
  FILE* fdopen_captured(int fd, const char* mode, Capture* c);

  static Capture* tracked(int fd);
  static void track(int fd, Capture* c);
  static void untrack(int fd);

  // With the state mutex: the stream's step for a capture, begun / a capture's end.
  bool begin_step(const std::string& raw_path, const std::string& brick_path, std::string* why);
  void capture_ended(Capture* c);
  brickfmt_stream* stream() { return stream_; }
  const CaptureConfig& config() const { return config_; }
  void count(bool written) { (written ? written_ : failed_).fetch_add(1); }
  void note_freopen(const char* path);
  void note_exec(const char* program) noexcept;  // says so when a capture dies with the process image
  void at_exit();
  std::mutex& mutex_for_fork() { return mutex_; }
  void remember_file(FILE* f, Capture* c);
  void forget_file(FILE* f);

 private:
  explicit Runtime(CaptureConfig config);
  bool open_stream_locked(const std::string& first_raw_dir, std::string* why);
  // Is `path`, opened with `flags`, one to capture? (Also: not the capture's own output.)
  bool wants(int dirfd, const char* path, int flags, std::string* resolved);

  CaptureConfig config_;
  std::mutex mutex_;
  brickfmt_stream* stream_ = nullptr;
  bool stream_failed_ = false;
  std::string series_path_;
  Capture* active_ = nullptr;  // one captured file at a time
  std::int64_t last_step_ = -1;
  std::vector<std::pair<FILE*, Capture*>> files_;  // our stdio streams still open (flushed at exit)
  std::atomic<std::uint64_t> written_{0}, failed_{0}, opened_{0};
  friend class Capture;
};

}  // namespace brickcapture
