#include "capture_log.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>

#include "real_functions.hpp"

namespace brickcapture {
namespace {
std::atomic<int> g_log_fd{STDERR_FILENO};
}  // namespace

void open_log(const std::string& path) {
  if (path.empty()) return;
  const int fd = BRICK_REAL(open)(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) {
    log_line("cannot open the log " + path + " (" + std::strerror(errno) + "); logging to stderr");
    return;
  }
  g_log_fd.store(fd);
}

void log_line(const std::string& message) noexcept {
  const int saved = errno;  // a hook's caller sees the errno of its own call
  std::string line;
  try {
    line = "brick-capture[" + std::to_string(::getpid()) + "]: " + message + "\n";
  } catch (...) {
    line.clear();  // no memory for the message: say nothing rather than fail the program's call
  }
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = BRICK_REAL(write)(g_log_fd.load(), line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  errno = saved;
}

}  // namespace brickcapture
