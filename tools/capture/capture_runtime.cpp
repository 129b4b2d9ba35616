#include "capture_runtime.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "brickfmt/version.hpp"
#include "capture_log.hpp"
#include "real_functions.hpp"

namespace brickcapture {
namespace {

constexpr int kMaxTrackedFd = 1 << 16;
std::atomic<Capture*> g_fds[kMaxTrackedFd];

enum State : int { kUninitialised = 0, kActive = 2, kInactive = 3 };
std::atomic<int> g_state{kUninitialised};
std::atomic<bool> g_forked_child{false};
Runtime* g_runtime = nullptr;  // never freed: hooks may run during and after exit
thread_local bool t_initialising = false;
std::mutex g_init_mutex;

std::string errno_text() { return std::strerror(errno); }

std::string cwd() {
  char buf[4096];
  return ::getcwd(buf, sizeof buf) ? std::string(buf) : std::string(".");
}

bool file_is_nonempty(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && st.st_size > 0;
}

bool file_exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

// pthread_atfork: the state mutex is held across fork so the child's copy is consistent;
// the child then turns the capture off (its helper threads did not survive the fork).
void before_fork() {
  if (g_runtime) g_runtime->mutex_for_fork().lock();
}
void after_fork_parent() {
  if (g_runtime) g_runtime->mutex_for_fork().unlock();
}
void after_fork_child() {
  g_forked_child.store(true);
  if (g_runtime) g_runtime->mutex_for_fork().unlock();
}

}  // namespace

bool in_forked_child() { return g_forked_child.load(std::memory_order_relaxed); }

// ---------------------------------------------------------------------------------------
// Runtime

Runtime::Runtime(CaptureConfig config) : config_(std::move(config)) {}

Runtime* Runtime::get() {
  const int state = g_state.load(std::memory_order_acquire);
  if (state == kActive) return in_forked_child() ? nullptr : g_runtime;
  if (state == kInactive || t_initialising) return nullptr;
  std::lock_guard<std::mutex> lock(g_init_mutex);
  if (g_state.load() == kUninitialised) {
    t_initialising = true;  // the hooks this runs into (and the library's) pass straight through
    const char* env = std::getenv("BRICK_CAPTURE");
    int next = kInactive;
    if (env && *env) {
      auto config = parse_capture_config(env);
      if (!config) {
        log_line("capture off: " + config.status().message());
      } else {
        open_log(config->log);
        // Everything the stream will check, checked before the program writes anything
        // (the output directory too when dir= names it).
        brickfmt_stream_options* opt = brickfmt_stream_options_new();
        int rc = opt ? brickfmt_stream_options_parse(opt, (config->stream_option_list() + "manifest=none").c_str())
                     : BRICKFMT_OUT_OF_MEMORY;
        const brickfmt_volume vol = {{config->dims[0], config->dims[1], config->dims[2]},
                                     static_cast<int32_t>(config->type),
                                     config->components,
                                     {config->spacing[0], config->spacing[1], config->spacing[2]},
                                     {config->origin[0], config->origin[1], config->origin[2]}};
        const std::string probe = (config->dir.empty() ? std::string("/tmp") : config->dir) + "/probe_%d.brick";
        if (rc == BRICKFMT_OK) rc = brickfmt_stream_check(probe.c_str(), &vol, opt);
        brickfmt_stream_options_free(opt);
        if (rc != BRICKFMT_OK) {
          log_line(std::string("capture off: BRICK_CAPTURE: ") + brickfmt_stream_last_error() +
                   " (files are written as the program writes them)");
        } else {
          g_runtime = new Runtime(std::move(*config));
          ::pthread_atfork(before_fork, after_fork_parent, after_fork_child);
          if (g_runtime->config_.verbose) log_line("capture on: pattern " + g_runtime->config_.pattern);
          next = kActive;
        }
      }
    }
    g_state.store(next, std::memory_order_release);
    t_initialising = false;
  }
  return g_state.load() == kActive && !in_forked_child() ? g_runtime : nullptr;
}

Capture* Runtime::tracked(int fd) {
  if (fd < 0 || fd >= kMaxTrackedFd || in_forked_child()) return nullptr;
  return g_fds[fd].load(std::memory_order_acquire);
}

void Runtime::track(int fd, Capture* c) {
  if (fd >= 0 && fd < kMaxTrackedFd) g_fds[fd].store(c, std::memory_order_release);
}

void Runtime::untrack(int fd) {
  if (fd >= 0 && fd < kMaxTrackedFd) g_fds[fd].store(nullptr, std::memory_order_release);
}

bool Runtime::wants(int dirfd, const char* path, int flags, std::string* resolved) {
  if (!path || !*path) return false;
  if ((flags & O_ACCMODE) == O_RDONLY) return false;
  if ((flags & O_DIRECTORY) || (flags & O_PATH)) return false;  // O_TMPFILE includes O_DIRECTORY
  *resolved = path;
  if (path[0] != '/' && dirfd != AT_FDCWD) {
    char link[64], dir[4096];
    std::snprintf(link, sizeof link, "/proc/self/fd/%d", dirfd);
    const ssize_t n = ::readlink(link, dir, sizeof dir - 1);
    if (n <= 0) return false;
    *resolved = std::string(dir, static_cast<std::size_t>(n)) + "/" + path;
  }
  if (!matches_pattern(config_, *resolved, cwd())) return false;
  // Never the capture's own output (a pattern like "*" matches everything).
  const std::string name = std::filesystem::path(*resolved).filename().string();
  if (name.ends_with(".brick") || name.ends_with(".series.json") || name.find(".tmp-") != std::string::npos) {
    return false;
  }
  return true;
}

bool Runtime::open_stream_locked(const std::string& first_raw_dir, std::string* why) {
  if (stream_) return true;
  if (stream_failed_) {
    *why = "the streaming writer could not be opened (said above)";
    return false;
  }
  series_path_ = config_.series.empty() ? default_series_path(config_, first_raw_dir) : config_.series;
  // The manifest records this as the files' pattern: the raw pattern with ".brick".
  std::string name = std::filesystem::path(config_.pattern).filename().string();
  const std::size_t dot = name.rfind('.');
  if (dot != std::string::npos && dot > 0) name = name.substr(0, dot);
  std::string escaped;
  for (char ch : name + ".brick") escaped += ch == '%' ? std::string("%%") : std::string(1, ch);
  const std::string dir = config_.dir.empty() ? first_raw_dir : config_.dir;
  const std::string pattern = (std::filesystem::path(dir.empty() ? "." : dir) / escaped).string();
  const brickfmt_volume vol = {{config_.dims[0], config_.dims[1], config_.dims[2]},
                               static_cast<int32_t>(config_.type),
                               config_.components,
                               {config_.spacing[0], config_.spacing[1], config_.spacing[2]},
                               {config_.origin[0], config_.origin[1], config_.origin[2]}};
  brickfmt_stream_options* opt = brickfmt_stream_options_new();
  int rc = opt ? brickfmt_stream_options_parse(opt, config_.stream_option_list().c_str()) : BRICKFMT_OUT_OF_MEMORY;
  if (rc == BRICKFMT_OK) rc = brickfmt_stream_options_set(opt, "manifest", series_path_.c_str());
  const std::string writer = std::string("brick-capture ") + brickfmt::library_version();
  if (rc == BRICKFMT_OK) rc = brickfmt_stream_options_set(opt, "writer", writer.c_str());
  if (rc == BRICKFMT_OK) rc = brickfmt_stream_open(pattern.c_str(), &vol, opt, &stream_);
  brickfmt_stream_options_free(opt);
  // brick-convert --offset N records the header it skipped; so does the capture.
  if (rc == BRICKFMT_OK && config_.offset > 0) {
    rc = brickfmt_stream_set_metadata(stream_, "raw_header_bytes", std::to_string(config_.offset).c_str());
  }
  if (rc != BRICKFMT_OK) {
    *why = brickfmt_stream_last_error();
    log_line("capture off: cannot open the streaming writer: " + *why);
    brickfmt_stream_close(stream_);
    stream_ = nullptr;
    stream_failed_ = true;
    return false;
  }
  return true;
}

bool Runtime::begin_step(const std::string& raw_path, const std::string& brick_path, std::string* why) {
  std::string dir = std::filesystem::path(raw_path).parent_path().string();
  if (!open_stream_locked(dir.empty() ? "." : dir, why)) return false;
  // A step that failed while the program went on is said now (never waiting for one).
  if (brickfmt_stream_poll(stream_) != BRICKFMT_OK) log_line(brickfmt_stream_last_error());
  std::int64_t step = step_index_from_name(raw_path);
  if (step <= last_step_) {  // no number, or not increasing: the next one
    if (last_step_ == INT64_MAX) {
      *why = "the last step had the largest index a step can have";
      return false;
    }
    step = last_step_ + 1;
  }
  if (brickfmt_stream_begin_step_path(stream_, step, static_cast<double>(step), brick_path.c_str()) != BRICKFMT_OK) {
    *why = brickfmt_stream_last_error();
    return false;
  }
  last_step_ = step;
  return true;
}

int Runtime::open_file(int dirfd, const char* path, int flags, mode_t mode, const std::function<int()>& open_real) {
  std::string resolved;
  if (!wants(dirfd, path, flags, &resolved)) return open_real();
  std::unique_lock<std::mutex> lock(mutex_);
  if (active_) {
    log_line(resolved + ": not captured: " + active_->raw_path() + " is still being captured (one file at a time)");
    lock.unlock();
    return open_real();
  }
  if (!(flags & O_TRUNC) && file_is_nonempty(resolved)) {
    log_line(resolved + ": not captured: opened without truncation while it already holds data");
    lock.unlock();
    return open_real();
  }
  const std::string brick = brick_path_for(config_, resolved);
  std::string why;
  if (!begin_step(resolved, brick, &why)) {
    log_line(resolved + ": not captured: " + why);
    lock.unlock();
    return open_real();
  }
  int fd = -1;
  bool passthrough = config_.passthrough;
  if (!passthrough && (flags & O_EXCL) && file_exists(resolved)) {
    brickfmt_stream_abandon_step(stream_);
    errno = EEXIST;
    return -1;
  }
  if (!passthrough) {
    // The program gets a descriptor on /dev/null: it may write, seek, sync and close as
    // with the file, and the bytes go only to the builder.
    fd = BRICK_REAL(open)("/dev/null", (flags & O_ACCMODE) | (flags & O_CLOEXEC));
    if (fd < 0) {
      log_line(resolved + ": /dev/null: " + errno_text() + "; writing the raw file instead");
      passthrough = true;
    }
  }
  if (passthrough) {
    fd = open_real();
    if (fd < 0) {
      const int e = errno;
      brickfmt_stream_abandon_step(stream_);
      errno = e;
      return fd;
    }
  }
  if (fd >= kMaxTrackedFd) {
    brickfmt_stream_abandon_step(stream_);
    log_line(resolved + ": not captured: descriptor " + std::to_string(fd) + " is above the capture's table");
    if (!passthrough) {
      BRICK_REAL(close)(fd);
      lock.unlock();
      return open_real();
    }
    return fd;
  }
  (void)mode;
  // The tee's bytes are read back from the file by the helper: the program's thread copies nothing.
  const int read_fd = passthrough ? BRICK_REAL(open)(resolved.c_str(), O_RDONLY | O_CLOEXEC) : -1;
  active_ = new Capture(*this, resolved, brick, (flags & O_APPEND) != 0, passthrough, read_fd);
  opened_.fetch_add(1);
  track(fd, active_);
  if (config_.verbose) log_line("capturing " + resolved + " -> " + brick);
  return fd;
}

void Runtime::capture_ended(Capture* c) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (active_ == c) active_ = nullptr;  // the Capture itself stays: stray calls may still name it
}

void Runtime::note_freopen(const char* path) {
  std::string resolved;
  if (wants(AT_FDCWD, path, O_WRONLY, &resolved)) {
    log_line(resolved + ": not captured: freopen reopens a stream in place, which the capture cannot follow");
  }
}

void Runtime::note_exec(const char* program) noexcept {
  try {
    std::lock_guard<std::mutex> lock(mutex_);
    if (active_) {
      log_line(active_->raw_path() + ": not captured: the program runs " + (program ? program : "?") +
               " (exec) while writing it; the raw file is what the programs write");
    }
  } catch (...) {
  }
}

void Runtime::remember_file(FILE* f, Capture* c) {
  std::lock_guard<std::mutex> lock(mutex_);
  files_.emplace_back(f, c);
}

void Runtime::forget_file(FILE* f) {
  std::lock_guard<std::mutex> lock(mutex_);
  files_.erase(std::remove_if(files_.begin(), files_.end(), [&](const auto& e) { return e.first == f; }), files_.end());
}

void Runtime::at_exit() {
  if (in_forked_child()) return;
  std::vector<std::pair<FILE*, Capture*>> files;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    files = files_;
  }
  // Bytes still in our stdio streams' buffers reach the capture now, not after it ends.
  for (const auto& [f, c] : files) std::fflush(f);
  Capture* open = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    open = active_;
  }
  if (open) open->finish_at_exit();
  g_state.store(kInactive);  // from here on every hook passes straight through
  if (stream_) {
    if (brickfmt_stream_close(stream_) != BRICKFMT_OK) log_line(brickfmt_stream_last_error());
    stream_ = nullptr;
  }
  const char* launched = std::getenv("BRICK_CAPTURE_PROGRAM_PID");
  if (opened_.load() == 0 && launched && std::to_string(::getpid()) == launched) {
    log_line("the program opened no file matching " + config_.pattern +
             " for writing: if it writes such files, it does so where the capture cannot see (raw system calls, "
             "io_uring, a statically linked helper) or in child processes (each reports for itself)");
  }
  if (config_.verbose || failed_.load() > 0) {
    log_line(std::to_string(opened_.load()) + " file(s) captured: " + std::to_string(written_.load()) + " complete, " +
             std::to_string(failed_.load()) + " failed" +
             (series_path_.empty() ? std::string() : "; series " + series_path_));
  }
}

// ---------------------------------------------------------------------------------------
// Capture

Capture::Capture(Runtime& runtime, std::string raw_path, std::string brick_path, bool append, bool passthrough,
                 int read_fd)
    : runtime_(runtime),
      raw_path_(std::move(raw_path)),
      brick_path_(std::move(brick_path)),
      append_(append),
      passthrough_(passthrough),
      reorder_(runtime.config().offset, runtime.config().volume_bytes(), runtime.config().reorder_limit(),
               /*keep_bytes=*/read_fd < 0),
      read_fd_(read_fd) {}

void Capture::fail(const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  fail_locked(why);
}

void Capture::fail_locked(const std::string& why) noexcept {
  if (failed_ || finished_) return;
  failed_ = true;
  if (runtime_.stream()) brickfmt_stream_abandon_step(runtime_.stream());
  try {
    log_line(raw_path_ + ": capture failed: " + why + "; no .brick" +
             (passthrough_ ? "; the raw file is written as the program writes it"
                           : " and, with passthrough=0, these bytes are not kept anywhere"));
  } catch (...) {
  }
}

void Capture::feed(std::uint64_t offset, const void* data, std::size_t bytes) {
  if (failed_ || finished_ || bytes == 0) return;
  brickfmt_stream* s = runtime_.stream();
  if (!s) return fail_locked("the capture ended (the program is exiting)");
  const std::uint64_t volume = runtime_.config().volume_bytes();
  // The volume's last byte is held back until the file is closed: the step's file is made
  // only once nothing can change the raw file any more (a rewrite would be refused first).
  // The tee hands on ranges of the raw file (read back by the helper from the page cache);
  // passthrough=0 has no file, and copies.
  const std::uint64_t header = runtime_.config().offset;
  auto sink = [&](std::uint64_t at, const std::byte* p, std::size_t n) -> brickfmt::Status {
    std::size_t put = n;
    if (at + n == volume) {
      if (p) last_ = p[n - 1];
      have_last_ = true;
      put = n - 1;
    }
    const int rc = put == 0        ? BRICKFMT_OK
                   : read_fd_ >= 0 ? brickfmt_stream_put_file(s, read_fd_, header + at, put)
                                   : brickfmt_stream_put_bytes(s, p, put, BRICKFMT_STREAM_COPY);
    return rc == BRICKFMT_OK ? brickfmt::Status::ok() : brickfmt::io_error(brickfmt_stream_last_error());
  };
  try {
    const brickfmt::Status st = reorder_.write(offset, static_cast<const std::byte*>(data), bytes, sink);
    if (!st) fail_locked(st.message());
  } catch (...) {  // out of memory holding out-of-order bytes: give up the step, never the program
    fail_locked("out of memory");
  }
}

std::uint64_t Capture::position_for_write(int fd) {
  if (append_) {
    struct stat st {};
    if (::fstat(fd, &st) == 0) return static_cast<std::uint64_t>(st.st_size);
  } else {
    const off_t at = BRICK_REAL(lseek)(fd, 0, SEEK_CUR);
    if (at >= 0) return static_cast<std::uint64_t>(at);
  }
  const int e = errno;
  fail_locked("its position cannot be read (" + std::string(std::strerror(e)) + "): not a regular file?");
  errno = e;
  return 0;
}

namespace {
std::uint64_t iov_total(const struct iovec* iov, int count) {
  std::uint64_t total = 0;
  for (int i = 0; i < count; ++i) total += iov[i].iov_len;
  return total;
}
}  // namespace

ssize_t Capture::write_at(int fd, const void* data, std::size_t bytes, const off_t* offset) {
  const struct iovec one { const_cast<void*>(data), bytes };
  return write_vector(fd, &one, 1, offset, [&] {
    return offset ? BRICK_REAL(pwrite)(fd, data, bytes, *offset) : BRICK_REAL(write)(fd, data, bytes);
  });
}

ssize_t Capture::writev_at(int fd, const struct iovec* iov, int count, const off_t* offset) {
  return write_vector(fd, iov, count, offset, [&] {
    return offset ? BRICK_REAL(pwritev)(fd, iov, count, *offset) : BRICK_REAL(writev)(fd, iov, count);
  });
}

ssize_t Capture::write_vector(int fd, const struct iovec* iov, int count, const off_t* offset,
                              const std::function<ssize_t()>& real) {
  if (count < 0 || (offset && *offset < 0)) return real();  // the C library's own EINVAL
  if (in_forked_child()) return passthrough_ ? real() : static_cast<ssize_t>(iov_total(iov, count));
  std::lock_guard<std::mutex> lock(mutex_);
  // Feeds the first `bytes` bytes of the vector, from file offset `at`.
  auto feed_vector = [&](std::uint64_t at, std::uint64_t bytes) {
    for (int i = 0; i < count && bytes > 0; ++i) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(iov[i].iov_len, bytes));
      feed(at, iov[i].iov_base, n);
      at += n;
      bytes -= n;
    }
  };
  if (!passthrough_) {  // the stand-in: the bytes go only to the builder
    const std::uint64_t total = iov_total(iov, count);
    const std::uint64_t at = offset ? static_cast<std::uint64_t>(*offset) : append_ ? extent_ : position_;
    feed_vector(at, total);
    if (!offset) position_ = at + total;
    extent_ = std::max(extent_, at + total);
    return static_cast<ssize_t>(total);
  }
  if (failed_ || finished_) return real();
  const std::uint64_t at = offset ? static_cast<std::uint64_t>(*offset) : position_for_write(fd);
  const ssize_t n = real();
  const int e = errno;
  if (n > 0) {
    extent_ = std::max(extent_, at + static_cast<std::uint64_t>(n));
    feed_vector(at, static_cast<std::uint64_t>(n));
  }
  errno = e;
  return n;
}

off_t Capture::lseek(int fd, off_t offset, int whence) {
  if (passthrough_ || in_forked_child()) return BRICK_REAL(lseek)(fd, offset, whence);
  std::lock_guard<std::mutex> lock(mutex_);
  long double to = 0;
  if (whence == SEEK_SET) {
    to = offset;
  } else if (whence == SEEK_CUR) {
    to = static_cast<long double>(position_) + offset;
  } else if (whence == SEEK_END) {
    to = static_cast<long double>(extent_) + offset;
  } else {
    errno = EINVAL;  // SEEK_DATA/SEEK_HOLE on the stand-in
    return -1;
  }
  if (to < 0 || to > static_cast<long double>(INT64_MAX)) {
    errno = EINVAL;
    return -1;
  }
  position_ = static_cast<std::uint64_t>(to);
  return static_cast<off_t>(position_);
}

int Capture::set_size(int fd, off_t length, bool truncate) {
  if (passthrough_ || in_forked_child()) {
    const int r = truncate ? BRICK_REAL(ftruncate)(fd, length) : BRICK_REAL(posix_fallocate)(fd, 0, length);
    if (r == 0 && !in_forked_child()) {
      std::lock_guard<std::mutex> lock(mutex_);
      sized_ = std::max<std::uint64_t>(sized_, static_cast<std::uint64_t>(length));
    }
    return r;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (length < 0) return truncate ? (errno = EINVAL, -1) : EINVAL;
  if (truncate) extent_ = static_cast<std::uint64_t>(length);
  extent_ = std::max(extent_, static_cast<std::uint64_t>(length));
  return 0;
}

void Capture::mapped_for_writing() {
  fail("the program maps the file for writing (mmap), and writes through a mapping cannot be seen");
}

int Capture::close(int fd) {
  if (in_forked_child()) return BRICK_REAL(close)(fd);
  std::unique_lock<std::mutex> lock(mutex_);
  if (--refs_ > 0) {
    lock.unlock();
    return BRICK_REAL(close)(fd);
  }
  std::int64_t size = -1;
  struct stat st {};
  if (passthrough_ && ::fstat(fd, &st) == 0) size = st.st_size;
  const int r = BRICK_REAL(close)(fd);
  const int e = errno;
  finish(size);
  lock.unlock();
  runtime_.capture_ended(this);
  errno = e;
  return r;
}

void Capture::finish_at_exit() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!finished_) {
      log_line(raw_path_ + ": still open as the program exits: finished as if closed");
      finish(-1);
    }
  }
  runtime_.capture_ended(this);
}

void Capture::finish(std::int64_t file_size) {
  if (finished_) return;
  const std::uint64_t header = runtime_.config().offset, volume = runtime_.config().volume_bytes();
  brickfmt_stream* s = runtime_.stream();
  if (!failed_) {
    const std::uint64_t seen = std::max(extent_, sized_);
    if (file_size >= 0 && static_cast<std::uint64_t>(file_size) > seen) {
      fail_locked("the file is " + std::to_string(file_size) + " bytes but the writes the capture saw end at byte " +
                  std::to_string(seen) +
                  ": something wrote to it unseen (a mapping, a forked child, sendfile, direct system calls)");
    } else if (!reorder_.complete() || !have_last_) {
      fail_locked("closed after " + std::to_string(reorder_.handed_on()) + " contiguous voxel bytes of " +
                  std::to_string(volume) + " (" + std::to_string(reorder_.held()) +
                  " more held out of order); the configuration says dims/type/components/offset give " +
                  std::to_string(header + volume) + " bytes");
    } else if (!s || (read_fd_ >= 0 ? brickfmt_stream_put_file(s, read_fd_, header + volume - 1, 1)
                                    : brickfmt_stream_put_bytes(s, &last_, 1, BRICKFMT_STREAM_COPY)) != BRICKFMT_OK) {
      fail_locked(s ? brickfmt_stream_last_error() : "the capture ended");
    } else {
      if (extent_ > header + volume) {
        log_line(raw_path_ + ": note: its " + std::to_string(extent_ - header - volume) +
                 " bytes after the volume are not part of " + brick_path_ +
                 " (brick-convert would record them as raw_trailing_bytes)");
      }
      if (runtime_.config().verbose) log_line("captured " + raw_path_ + " -> " + brick_path_);
      runtime_.count(true);
    }
  }
  if (failed_) runtime_.count(false);
  finished_ = true;
  if (read_fd_ >= 0) BRICK_REAL(close)(read_fd_);  // the stream reads through its own duplicate
  read_fd_ = -1;
}

}  // namespace brickcapture
