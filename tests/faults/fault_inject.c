// LD_PRELOAD fault injector for the fault tests (tests/faults/fault_test.sh): makes
// the system calls the library and the tools use fail the way a full disk, a bad
// sector or a slow disk does, where no real device can (no root, no small
// filesystem). Configured by environment variables, all optional:
//   BRICKFMT_FAULT_MATCH=TEXT        only files whose path (for O_TMPFILE: the directory)
//                                    contains TEXT are affected (default: every file)
//   BRICKFMT_FAULT_WRITE_LIMIT=N     the disk holds N bytes: the write that crosses N bytes
//                                    in total (pwrite, write, copy_file_range) is cut short,
//                                    the next fails with ENOSPC
//   BRICKFMT_FAULT_READ_EIO=OFFSET   a pread/read covering this byte fails with EIO
//   BRICKFMT_FAULT_READ_MAX=N        every read returns at most N bytes (short reads)
//   BRICKFMT_FAULT_READ_DELAY_US=N   every read sleeps N microseconds first (a slow disk)
// Standard streams (fd 0..2) and files not matched are never touched.
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

#define MAX_FDS 4096

static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;
static unsigned char g_matched[MAX_FDS];  // 1: fd refers to a matched file
static atomic_llong g_written;

static long long env_ll(const char* name, long long fallback) {
  const char* v = getenv(name);
  return v && *v ? atoll(v) : fallback;
}

static int path_matches(const char* path) {
  const char* m = getenv("BRICKFMT_FAULT_MATCH");
  return path && (!m || !*m || strstr(path, m) != NULL);
}

static void remember(int fd, const char* path) {
  if (fd < 3 || fd >= MAX_FDS) return;
  pthread_mutex_lock(&g_lock);
  g_matched[fd] = (unsigned char)path_matches(path);
  pthread_mutex_unlock(&g_lock);
}

static int matched(int fd) {
  if (fd < 3 || fd >= MAX_FDS) return 0;
  pthread_mutex_lock(&g_lock);
  const int m = g_matched[fd];
  pthread_mutex_unlock(&g_lock);
  return m;
}

#define REAL(ret, name, ...)                                 \
  static ret (*real_##name)(__VA_ARGS__);                    \
  static void load_##name(void) {                            \
    if (!real_##name) real_##name = dlsym(RTLD_NEXT, #name); \
  }

REAL(int, open, const char*, int, ...)
REAL(int, open64, const char*, int, ...)
REAL(int, openat, int, const char*, int, ...)
REAL(int, openat64, int, const char*, int, ...)
REAL(int, close, int)
REAL(ssize_t, pwrite, int, const void*, size_t, off_t)
REAL(ssize_t, pwrite64, int, const void*, size_t, off_t)
REAL(ssize_t, write, int, const void*, size_t)
REAL(ssize_t, pread, int, void*, size_t, off_t)
REAL(ssize_t, pread64, int, void*, size_t, off_t)
REAL(ssize_t, read, int, void*, size_t)
REAL(ssize_t, copy_file_range, int, loff_t*, int, loff_t*, size_t, unsigned)

// How much of an n-byte write at the current fill the disk takes; -1 (errno ENOSPC) when none.
static ssize_t admit_write(int fd, size_t n) {
  if (!matched(fd)) return (ssize_t)n;
  const long long limit = env_ll("BRICKFMT_FAULT_WRITE_LIMIT", -1);
  if (limit < 0) return (ssize_t)n;
  const long long before = atomic_fetch_add(&g_written, (long long)n);
  if (before >= limit) {
    atomic_fetch_sub(&g_written, (long long)n);
    errno = ENOSPC;
    return -1;
  }
  if (before + (long long)n > limit) {
    atomic_fetch_sub(&g_written, before + (long long)n - limit);
    return (ssize_t)(limit - before);
  }
  return (ssize_t)n;
}

// Applies the read faults; returns the size to read, or -1 (errno set).
static ssize_t admit_read(int fd, size_t n, long long offset) {
  if (!matched(fd)) return (ssize_t)n;
  const long long delay = env_ll("BRICKFMT_FAULT_READ_DELAY_US", 0);
  if (delay > 0) usleep((useconds_t)delay);
  const long long bad = env_ll("BRICKFMT_FAULT_READ_EIO", -1);
  if (bad >= 0 && offset >= 0 && bad >= offset && bad < offset + (long long)n) {
    errno = EIO;
    return -1;
  }
  const long long max = env_ll("BRICKFMT_FAULT_READ_MAX", 0);
  if (max > 0 && (long long)n > max) return (ssize_t)max;
  return (ssize_t)n;
}

static int open_common(int (*real)(), int dirfd, int use_dir, const char* path, int flags, mode_t mode) {
  const int fd = use_dir ? ((int (*)(int, const char*, int, mode_t))real)(dirfd, path, flags, mode)
                         : ((int (*)(const char*, int, mode_t))real)(path, flags, mode);
  if (fd >= 0) remember(fd, path);
  return fd;
}

#define OPEN_MODE(flags)                   \
  mode_t mode = 0;                         \
  if ((flags) & (O_CREAT | __O_TMPFILE)) { \
    va_list ap;                            \
    va_start(ap, flags);                   \
    mode = (mode_t)va_arg(ap, int);        \
    va_end(ap);                            \
  }

int open(const char* path, int flags, ...) {
  OPEN_MODE(flags);
  load_open();
  return open_common((int (*)())real_open, 0, 0, path, flags, mode);
}
int open64(const char* path, int flags, ...) {
  OPEN_MODE(flags);
  load_open64();
  return open_common((int (*)())real_open64, 0, 0, path, flags, mode);
}
int openat(int dirfd, const char* path, int flags, ...) {
  OPEN_MODE(flags);
  load_openat();
  return open_common((int (*)())real_openat, dirfd, 1, path, flags, mode);
}
int openat64(int dirfd, const char* path, int flags, ...) {
  OPEN_MODE(flags);
  load_openat64();
  return open_common((int (*)())real_openat64, dirfd, 1, path, flags, mode);
}

int close(int fd) {
  load_close();
  if (fd >= 3 && fd < MAX_FDS) {
    pthread_mutex_lock(&g_lock);
    g_matched[fd] = 0;
    pthread_mutex_unlock(&g_lock);
  }
  return real_close(fd);
}

ssize_t pwrite(int fd, const void* buf, size_t n, off_t off) {
  load_pwrite();
  const ssize_t ok = admit_write(fd, n);
  return ok < 0 ? -1 : real_pwrite(fd, buf, (size_t)ok, off);
}
ssize_t pwrite64(int fd, const void* buf, size_t n, off_t off) {
  load_pwrite64();
  const ssize_t ok = admit_write(fd, n);
  return ok < 0 ? -1 : real_pwrite64(fd, buf, (size_t)ok, off);
}
ssize_t write(int fd, const void* buf, size_t n) {
  load_write();
  const ssize_t ok = admit_write(fd, n);
  return ok < 0 ? -1 : real_write(fd, buf, (size_t)ok);
}
ssize_t copy_file_range(int in, loff_t* in_off, int out, loff_t* out_off, size_t n, unsigned flags) {
  load_copy_file_range();
  const ssize_t ok = admit_write(out, n);
  return ok < 0 ? -1 : real_copy_file_range(in, in_off, out, out_off, (size_t)ok, flags);
}

ssize_t pread(int fd, void* buf, size_t n, off_t off) {
  load_pread();
  const ssize_t ok = admit_read(fd, n, (long long)off);
  return ok < 0 ? -1 : real_pread(fd, buf, (size_t)ok, off);
}
ssize_t pread64(int fd, void* buf, size_t n, off_t off) {
  load_pread64();
  const ssize_t ok = admit_read(fd, n, (long long)off);
  return ok < 0 ? -1 : real_pread64(fd, buf, (size_t)ok, off);
}
ssize_t read(int fd, void* buf, size_t n) {
  load_read();
  const long long pos = matched(fd) ? (long long)lseek(fd, 0, SEEK_CUR) : -1;
  const ssize_t ok = admit_read(fd, n, pos);
  return ok < 0 ? -1 : real_read(fd, buf, (size_t)ok);
}
