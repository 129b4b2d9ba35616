// The functions libbrick_capture.so defines in front of the C library's (LD_PRELOAD):
// the open family, the write family, seeks, sizes, duplicates, mappings and closes. Each
// passes straight to the C library unless its file is captured (one atomic load for a
// descriptor; a pattern match for a name), and always returns the C library's result.
//
// Which names: glibc's stdio reaches the kernel through internal calls (fopen → __open,
// fwrite → __write), so stdio is caught at fopen/fdopen (capture_stdio.cpp); the
// descriptor calls are caught by name, with the 64-bit and _FORTIFY_SOURCE variants
// (open64, __open_2, ...) that programs link against.
#include <fcntl.h>
#include <stdarg.h>

#include <sys/mman.h>
#include <sys/uio.h>
#include <unistd.h>
#include <string>
#include <vector>

#include "capture_log.hpp"
#include "capture_runtime.hpp"
#include "real_functions.hpp"

using brickcapture::Capture;
using brickcapture::Runtime;

extern "C" {
int __open_2(const char* path, int flags);
int __open64_2(const char* path, int flags);
int __openat_2(int dirfd, const char* path, int flags);
int __openat64_2(int dirfd, const char* path, int flags);
}

namespace {

bool needs_mode(int flags) { return (flags & O_CREAT) != 0 || (flags & O_TMPFILE) == O_TMPFILE; }

// Declares `mode`: open's variadic third argument, when the flags say there is one.
#define BRICK_OPEN_MODE(flags) \
  mode_t mode = 0;             \
  if (needs_mode(flags)) {     \
    va_list ap;                \
    va_start(ap, flags);       \
    mode = va_arg(ap, mode_t); \
    va_end(ap);                \
  }

// Nothing the capture throws (it allocates: names, buffers) may reach the program's C
// frames: a hook that meets an exception lets the C library do the program's call.
template <class Real>
int open_hook(int dirfd, const char* path, int flags, mode_t mode, Real real) {
  Runtime* r = Runtime::get();
  if (!r) return real();
  bool called = false;
  int result = -1;
  auto once = [&] {
    called = true;
    return result = real();
  };
  try {
    return r->open_file(dirfd, path, flags, mode, once);
  } catch (...) {
    brickcapture::log_line(std::string(path ? path : "?") + ": not captured: out of memory");
    return called ? result : real();
  }
}

// A duplicate of a captured descriptor refers to the same file: same capture.
int dup_hook(int from, int to) {
  if (to >= 0) {
    if (Capture* c = Runtime::tracked(from)) {
      c->add_reference();
      Runtime::track(to, c);
    }
  }
  return to;
}

// dup2/dup3 onto a captured descriptor closes it first.
void closed_by_dup(int fd) noexcept {
  if (Capture* c = Runtime::tracked(fd)) {
    Runtime::untrack(fd);
    const int keep = BRICK_REAL(dup)(fd);  // close it through the capture, on a copy
    if (keep >= 0) c->close(keep);
  }
}

template <class Real>
FILE* fopen_hook(const char* path, const char* mode, Real real) {
  Runtime* r = Runtime::get();
  if (!r) return real();
  try {
    return r->open_stream_file(path, mode, real);
  } catch (...) {  // before any file was opened: the allocations come first
    brickcapture::log_line(std::string(path ? path : "?") + ": not captured: out of memory");
    return real();
  }
}

}  // namespace

extern "C" {

int open(const char* path, int flags, ...) {
  BRICK_OPEN_MODE(flags)
  return open_hook(AT_FDCWD, path, flags, mode, [&] { return BRICK_REAL(open)(path, flags, mode); });
}

int open64(const char* path, int flags, ...) {
  BRICK_OPEN_MODE(flags)
  return open_hook(AT_FDCWD, path, flags, mode, [&] { return BRICK_REAL(open64)(path, flags, mode); });
}

int openat(int dirfd, const char* path, int flags, ...) {
  BRICK_OPEN_MODE(flags)
  return open_hook(dirfd, path, flags, mode, [&] { return BRICK_REAL(openat)(dirfd, path, flags, mode); });
}

int openat64(int dirfd, const char* path, int flags, ...) {
  BRICK_OPEN_MODE(flags)
  return open_hook(dirfd, path, flags, mode, [&] { return BRICK_REAL(openat64)(dirfd, path, flags, mode); });
}

int __open_2(const char* path, int flags) {
  return open_hook(AT_FDCWD, path, flags, 0, [&] { return BRICK_REAL(__open_2)(path, flags); });
}
int __open64_2(const char* path, int flags) {
  return open_hook(AT_FDCWD, path, flags, 0, [&] { return BRICK_REAL(__open64_2)(path, flags); });
}
int __openat_2(int dirfd, const char* path, int flags) {
  return open_hook(dirfd, path, flags, 0, [&] { return BRICK_REAL(__openat_2)(dirfd, path, flags); });
}
int __openat64_2(int dirfd, const char* path, int flags) {
  return open_hook(dirfd, path, flags, 0, [&] { return BRICK_REAL(__openat64_2)(dirfd, path, flags); });
}

int creat(const char* path, mode_t mode) {
  return open_hook(AT_FDCWD, path, O_CREAT | O_WRONLY | O_TRUNC, mode, [&] { return BRICK_REAL(creat)(path, mode); });
}
int creat64(const char* path, mode_t mode) {
  return open_hook(AT_FDCWD, path, O_CREAT | O_WRONLY | O_TRUNC, mode, [&] { return BRICK_REAL(creat64)(path, mode); });
}

FILE* fopen(const char* path, const char* mode) {
  return fopen_hook(path, mode, [&] { return BRICK_REAL(fopen)(path, mode); });
}
FILE* fopen64(const char* path, const char* mode) {
  return fopen_hook(path, mode, [&] { return BRICK_REAL(fopen64)(path, mode); });
}

FILE* fdopen(int fd, const char* mode) {
  Capture* c = Runtime::tracked(fd);
  Runtime* r = Runtime::get();
  if (!c || !r) return BRICK_REAL(fdopen)(fd, mode);
  return r->fdopen_captured(fd, mode, c);
}

FILE* freopen(const char* path, const char* mode, FILE* stream) {
  if (Runtime* r = Runtime::get()) r->note_freopen(path);
  return BRICK_REAL(freopen)(path, mode, stream);
}
FILE* freopen64(const char* path, const char* mode, FILE* stream) {
  if (Runtime* r = Runtime::get()) r->note_freopen(path);
  return BRICK_REAL(freopen64)(path, mode, stream);
}

ssize_t write(int fd, const void* data, size_t bytes) {
  if (Capture* c = Runtime::tracked(fd)) return c->write_at(fd, data, bytes, nullptr);
  return BRICK_REAL(write)(fd, data, bytes);
}

ssize_t pwrite(int fd, const void* data, size_t bytes, off_t offset) {
  if (Capture* c = Runtime::tracked(fd)) return c->write_at(fd, data, bytes, &offset);
  return BRICK_REAL(pwrite)(fd, data, bytes, offset);
}
ssize_t pwrite64(int fd, const void* data, size_t bytes, off64_t offset) {
  if (Capture* c = Runtime::tracked(fd)) return c->write_at(fd, data, bytes, &offset);
  return BRICK_REAL(pwrite64)(fd, data, bytes, offset);
}

ssize_t writev(int fd, const struct iovec* iov, int count) {
  if (Capture* c = Runtime::tracked(fd)) return c->writev_at(fd, iov, count, nullptr);
  return BRICK_REAL(writev)(fd, iov, count);
}
ssize_t pwritev(int fd, const struct iovec* iov, int count, off_t offset) {
  if (Capture* c = Runtime::tracked(fd)) return c->writev_at(fd, iov, count, &offset);
  return BRICK_REAL(pwritev)(fd, iov, count, offset);
}
ssize_t pwritev64(int fd, const struct iovec* iov, int count, off64_t offset) {
  if (Capture* c = Runtime::tracked(fd)) return c->writev_at(fd, iov, count, &offset);
  return BRICK_REAL(pwritev64)(fd, iov, count, offset);
}

off_t lseek(int fd, off_t offset, int whence) {
  if (Capture* c = Runtime::tracked(fd)) return c->lseek(fd, offset, whence);
  return BRICK_REAL(lseek)(fd, offset, whence);
}
off64_t lseek64(int fd, off64_t offset, int whence) {
  if (Capture* c = Runtime::tracked(fd)) return c->lseek(fd, offset, whence);
  return BRICK_REAL(lseek64)(fd, offset, whence);
}

int ftruncate(int fd, off_t length) {
  if (Capture* c = Runtime::tracked(fd)) return c->set_size(fd, length, true);
  return BRICK_REAL(ftruncate)(fd, length);
}
int ftruncate64(int fd, off64_t length) {
  if (Capture* c = Runtime::tracked(fd)) return c->set_size(fd, length, true);
  return BRICK_REAL(ftruncate64)(fd, length);
}
int posix_fallocate(int fd, off_t offset, off_t length) {
  if (Capture* c = Runtime::tracked(fd)) return c->set_size(fd, offset + length, false);
  return BRICK_REAL(posix_fallocate)(fd, offset, length);
}
int posix_fallocate64(int fd, off64_t offset, off64_t length) {
  if (Capture* c = Runtime::tracked(fd)) return c->set_size(fd, offset + length, false);
  return BRICK_REAL(posix_fallocate64)(fd, offset, length);
}

void* mmap(void* address, size_t length, int prot, int flags, int fd, off_t offset) {
  if (Capture* c = Runtime::tracked(fd))
    if ((prot & PROT_WRITE) && (flags & MAP_SHARED)) c->mapped_for_writing();
  return BRICK_REAL(mmap)(address, length, prot, flags, fd, offset);
}
void* mmap64(void* address, size_t length, int prot, int flags, int fd, off64_t offset) {
  if (Capture* c = Runtime::tracked(fd))
    if ((prot & PROT_WRITE) && (flags & MAP_SHARED)) c->mapped_for_writing();
  return BRICK_REAL(mmap64)(address, length, prot, flags, fd, offset);
}

int close(int fd) {
  if (Capture* c = Runtime::tracked(fd)) {
    Runtime::untrack(fd);
    return c->close(fd);
  }
  return BRICK_REAL(close)(fd);
}

int dup(int fd) { return dup_hook(fd, BRICK_REAL(dup)(fd)); }

int dup2(int from, int to) {
  if (from != to) closed_by_dup(to);
  return dup_hook(from, BRICK_REAL(dup2)(from, to));
}

int dup3(int from, int to, int flags) {
  if (from != to) closed_by_dup(to);
  return dup_hook(from, BRICK_REAL(dup3)(from, to, flags));
}

// fcntl's third argument is an int, a long or a pointer; passing it on as a pointer-sized
// value is what glibc's own wrappers do.
int fcntl(int fd, int cmd, ...) {
  va_list ap;
  va_start(ap, cmd);
  void* arg = va_arg(ap, void*);
  va_end(ap);
  const int r = BRICK_REAL(fcntl)(fd, cmd, arg);
  if (cmd == F_DUPFD || cmd == F_DUPFD_CLOEXEC) return dup_hook(fd, r);
  return r;
}
int fcntl64(int fd, int cmd, ...) {
  va_list ap;
  va_start(ap, cmd);
  void* arg = va_arg(ap, void*);
  va_end(ap);
  const int r = BRICK_REAL(fcntl64)(fd, cmd, arg);
  if (cmd == F_DUPFD || cmd == F_DUPFD_CLOEXEC) return dup_hook(fd, r);
  return r;
}

// exec replaces the process with the capture's state: a file being captured then gives
// no .brick (its step dies with the old image; the raw file is the program's as ever).
int execve(const char* path, char* const argv[], char* const envp[]) {
  if (Runtime* r = Runtime::get()) r->note_exec(path);
  return BRICK_REAL(execve)(path, argv, envp);
}
int execv(const char* path, char* const argv[]) {
  if (Runtime* r = Runtime::get()) r->note_exec(path);
  return BRICK_REAL(execv)(path, argv);
}
int execvp(const char* file, char* const argv[]) {
  if (Runtime* r = Runtime::get()) r->note_exec(file);
  return BRICK_REAL(execvp)(file, argv);
}
int execvpe(const char* file, char* const argv[], char* const envp[]) {
  if (Runtime* r = Runtime::get()) r->note_exec(file);
  return BRICK_REAL(execvpe)(file, argv, envp);
}

// The list forms (variadic) gather their arguments and go through the vector forms, as
// glibc's own do.
int execl(const char* path, const char* arg, ...) {
  std::vector<char*> argv{const_cast<char*>(arg)};
  va_list ap;
  va_start(ap, arg);
  while (argv.back()) argv.push_back(va_arg(ap, char*));
  va_end(ap);
  return execv(path, argv.data());
}
int execlp(const char* file, const char* arg, ...) {
  std::vector<char*> argv{const_cast<char*>(arg)};
  va_list ap;
  va_start(ap, arg);
  while (argv.back()) argv.push_back(va_arg(ap, char*));
  va_end(ap);
  return execvp(file, argv.data());
}
int execle(const char* path, const char* arg, ...) {
  std::vector<char*> argv{const_cast<char*>(arg)};
  va_list ap;
  va_start(ap, arg);
  while (argv.back()) argv.push_back(va_arg(ap, char*));
  char* const* envp = va_arg(ap, char* const*);
  va_end(ap);
  return execve(path, argv.data(), envp);
}

}  // extern "C"

// At exit (after the program's atexit handlers, before stdio's final flush): unflushed
// stdio bytes are pushed through, an open capture is finished, the last step is waited for.
__attribute__((destructor)) static void brick_capture_at_exit() {
  try {
    if (Runtime* r = Runtime::get()) r->at_exit();
  } catch (...) {
    brickcapture::log_line("out of memory while finishing at exit");
  }
}
