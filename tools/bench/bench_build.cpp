#include "bench_build.hpp"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <memory>
#include <type_traits>
#include <vector>

#include "brickfmt/rebrick.hpp"
#include "cli_common.hpp"

namespace brickbench {
namespace {

// What the child sends back: the error code, the numbers (plain values: they
// cross the pipe as bytes), then the message.
struct Wire {
  std::uint8_t code = 0;
  BuildResult result;
  std::uint32_t message_bytes = 0;
};
static_assert(std::is_trivially_copyable_v<Wire>);

void write_all(int fd, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

std::string read_all(int fd) {
  std::string out;
  char buf[4096];
  for (;;) {
    const ssize_t r = ::read(fd, buf, sizeof buf);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) break;
    out.append(buf, static_cast<std::size_t>(r));
  }
  return out;
}

brickfmt::Status run_build(const InputSpec& input, brickfmt::BuildOptions options, const std::string& output,
                           const std::string& note, bool progress, BuildResult* result) {
  brickcli::ProgressLine line(progress);
  options.progress = [&](const brickfmt::BuildProgress& p) {
    if (brickcli::interrupted()) return false;
    const double f = p.slices_total ? double(p.slices_done) / double(p.slices_total) : 0;
    line.update(f, p.input_bytes_done, note + (p.assembling ? " (assembling)" : ""));
    return true;
  };
  brickfmt::Result<brickfmt::BuildReport> r = brickfmt::internal_error("no build");
  if (input.is_brick) {
    BRICKFMT_ASSIGN_OR_RETURN(brickfmt::Reader reader, brickfmt::Reader::open(input.path));
    brickfmt::BrickCache cache(reader, std::uint64_t{256} << 20, brickfmt::CachePolicy::kLru);
    brickfmt::BrickFileSource source(cache, 0);
    r = brickfmt::build_file(source, options, output);
  } else {
    BRICKFMT_ASSIGN_OR_RETURN(auto source, brickconv::open_volume(input.path, "", input.import));
    r = brickfmt::build_file(*source, options, output);
  }
  line.finish();
  if (!r) return r.status();
  *result = BuildResult{r->seconds, r->input_bytes, r->file_bytes, r->payload_bytes, r->bricks, r->constant_bricks, 0};
  return brickfmt::Status::ok();
}

}  // namespace

bool is_brick_file(const std::string& path) {
  return path.size() > 6 && path.compare(path.size() - 6, 6, ".brick") == 0;
}

brickfmt::Result<brickfmt::VolumeDesc> describe_input(const InputSpec& input) {
  if (input.is_brick) {
    BRICKFMT_ASSIGN_OR_RETURN(brickfmt::Reader reader, brickfmt::Reader::open(input.path));
    return reader.description().volume;
  }
  BRICKFMT_ASSIGN_OR_RETURN(auto source, brickconv::open_volume(input.path, "", input.import));
  return source->describe();
}

brickfmt::Result<BuildResult> build_in_child(const InputSpec& input, const brickfmt::BuildOptions& options,
                                             const std::string& output, const std::string& note, bool progress) {
  int fds[2];
  if (::pipe(fds) != 0) return brickfmt::internal_error(std::string("pipe: ") + std::strerror(errno));
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return brickfmt::internal_error(std::string("fork: ") + std::strerror(errno));
  }
  if (pid == 0) {
    ::close(fds[0]);
    Wire w;
    const brickfmt::Status s = run_build(input, options, output, note, progress, &w.result);
    w.code = static_cast<std::uint8_t>(s.code());
    const std::string& m = s.message();
    w.message_bytes = static_cast<std::uint32_t>(m.size());
    write_all(fds[1], &w, sizeof w);
    write_all(fds[1], m.data(), m.size());
    ::close(fds[1]);
    ::_exit(0);
  }
  ::close(fds[1]);
  const std::string bytes = read_all(fds[0]);
  ::close(fds[0]);
  int wstatus = 0;
  struct rusage ru {};
  while (::wait4(pid, &wstatus, 0, &ru) < 0 && errno == EINTR) {
  }
  Wire w;
  if (bytes.size() < sizeof w || !WIFEXITED(wstatus))
    return brickfmt::internal_error(
        "the build of " + output + " died" +
        (WIFSIGNALED(wstatus) ? " (signal " + std::to_string(WTERMSIG(wstatus)) + ")" : ""));
  std::memcpy(&w, bytes.data(), sizeof w);
  if (w.code != 0) {
    const std::string msg = bytes.substr(sizeof w, w.message_bytes);
    return brickfmt::Status(static_cast<brickfmt::ErrorCode>(w.code), msg);
  }
  BuildResult r = w.result;
  r.peak_rss_bytes = static_cast<std::uint64_t>(ru.ru_maxrss) * 1024;
  return r;
}

}  // namespace brickbench
