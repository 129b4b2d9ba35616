// Captured stdio streams. glibc's fwrite, fputc, fprintf ... write through internal calls
// that no interposer sees, so a captured fopen returns a stream of the capture's own
// (fopencookie) whose write, seek and close functions are the capture's: every byte any
// stdio function writes arrives here, with its position. Its descriptor is the real one
// (fileno() works: libstdc++'s ofstream writes through it, and those writes are captured
// by the write hooks).
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>

#include "capture_log.hpp"
#include "capture_runtime.hpp"
#include "real_functions.hpp"

namespace brickcapture {
namespace {

struct CookieFile {
  Runtime& runtime;
  Capture* capture;
  int fd;
  FILE* file = nullptr;
};

ssize_t cookie_write(void* cookie, const char* data, std::size_t bytes) {
  auto* k = static_cast<CookieFile*>(cookie);
  std::size_t done = 0;
  while (done < bytes) {  // as glibc's own file streams do: all of it, or an error
    const ssize_t n = k->capture->write_at(k->fd, data + done, bytes - done, nullptr);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return done > 0 ? static_cast<ssize_t>(done) : n;
    done += static_cast<std::size_t>(n);
  }
  return static_cast<ssize_t>(done);
}

ssize_t cookie_read(void* cookie, char* data, std::size_t bytes) {
  auto* k = static_cast<CookieFile*>(cookie);
  return k->capture->passthrough() ? BRICK_REAL(read)(k->fd, data, bytes) : 0;
}

int cookie_seek(void* cookie, off64_t* position, int whence) {
  auto* k = static_cast<CookieFile*>(cookie);
  const off_t at = k->capture->lseek(k->fd, *position, whence);
  if (at < 0) return -1;
  *position = at;
  return 0;
}

int cookie_close(void* cookie) {
  auto* k = static_cast<CookieFile*>(cookie);
  Runtime::untrack(k->fd);
  k->runtime.forget_file(k->file);
  const int r = k->capture->close(k->fd);
  delete k;
  return r;
}

// fopen's mode → open's flags; false for a mode the capture leaves to the C library.
bool flags_for_mode(const char* mode, int* flags) {
  if (!mode) return false;
  int f = 0;
  switch (mode[0]) {
    case 'r':
      f = O_RDONLY;
      break;
    case 'w':
      f = O_WRONLY | O_CREAT | O_TRUNC;
      break;
    case 'a':
      f = O_WRONLY | O_CREAT | O_APPEND;
      break;
    default:
      return false;
  }
  for (const char* p = mode + 1; *p; ++p) {
    if (*p == '+') f = (f & ~O_ACCMODE) | O_RDWR;
    if (*p == 'x') f |= O_EXCL;
    if (*p == 'e') f |= O_CLOEXEC;
    if (*p == ',') return false;  // ",ccs=": a wide-character encoding
  }
  *flags = f;
  return true;
}

}  // namespace

FILE* Runtime::fdopen_captured(int fd, const char* mode, Capture* c) {
  auto* k = new CookieFile{*this, c, fd};
  const cookie_io_functions_t io{cookie_read, cookie_write, cookie_seek, cookie_close};
  FILE* f = ::fopencookie(k, mode, io);
  if (!f) {
    delete k;
    return nullptr;
  }
  // glibc's FILE is a public struct and _fileno its descriptor field; a cookie stream has
  // none (-2), which would break fileno() and everything built on it.
  f->_fileno = fd;
  k->file = f;
  remember_file(f, c);
  return f;
}

FILE* Runtime::open_stream_file(const char* path, const char* mode, const std::function<FILE*()>& fopen_real) {
  int flags = 0;
  std::string resolved;
  if (!flags_for_mode(mode, &flags) || !wants(AT_FDCWD, path, flags, &resolved)) return fopen_real();
  const int fd = open_file(AT_FDCWD, path, flags, 0666, [&] { return BRICK_REAL(open)(path, flags, 0666); });
  if (fd < 0) return nullptr;
  Capture* c = tracked(fd);
  if (!c) return BRICK_REAL(fdopen)(fd, mode);  // declined (it said why): a plain stream on the file
  FILE* f = nullptr;
  try {
    f = fdopen_captured(fd, mode, c);
  } catch (...) {
    errno = ENOMEM;
  }
  if (f) return f;
  const int e = errno;
  untrack(fd);
  c->fail("no stdio stream could be made for it");
  capture_ended(c);
  if (c->passthrough()) return BRICK_REAL(fdopen)(fd, mode);  // the program's stream, on its own file
  BRICK_REAL(close)(fd);  // a stand-in nobody could write through: fopen fails, as it would without memory
  errno = e;
  return nullptr;
}

}  // namespace brickcapture
