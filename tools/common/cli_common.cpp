#include "cli_common.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "brickfmt/format.hpp"
#include "brickfmt/value_text.hpp"
#include "brickfmt/version.hpp"

namespace brickcli {

int exit_code_for(const brickfmt::Status& s) {
  using brickfmt::ErrorCode;
  switch (s.code()) {
    case ErrorCode::kOk:
      return kExitOk;
    case ErrorCode::kInvalidArgument:
      return kExitUsage;
    case ErrorCode::kIo:
      return kExitIo;
    case ErrorCode::kCorrupt:
      return kExitCorrupt;
    case ErrorCode::kUnsupported:
      return kExitUnsupported;
    case ErrorCode::kOutOfMemory:
      return kExitMemory;
    case ErrorCode::kCancelled:
      return kExitCancelled;
    case ErrorCode::kInternal:
      return kExitInternal;
  }
  return kExitInternal;
}

std::optional<std::uint64_t> parse_size(std::string_view text) { return brickfmt::parse_byte_size(text); }

std::string format_bytes(std::uint64_t bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  double v = static_cast<double>(bytes);
  int u = 0;
  while (v >= 1024 && u < 4) {
    v /= 1024;
    ++u;
  }
  char buf[32];
  if (u == 0) {
    std::snprintf(buf, sizeof buf, "%llu B", static_cast<unsigned long long>(bytes));
  } else {
    std::snprintf(buf, sizeof buf, "%.2f %s", v, units[u]);
  }
  return buf;
}

std::optional<brickfmt::Vec3u> parse_vec3u(std::string_view text, bool allow_scalar) {
  return brickfmt::parse_vec3u_text(text, allow_scalar);
}

std::optional<brickfmt::Vec3d> parse_vec3d(std::string_view text, bool allow_scalar) {
  return brickfmt::parse_vec3d_text(text, allow_scalar);
}

namespace {
std::atomic<bool> g_interrupted{false};
extern "C" void on_signal(int) { g_interrupted.store(true); }
}  // namespace

void install_interrupt_handler() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);
}

bool interrupted() { return g_interrupted.load(); }

ProgressLine::ProgressLine(bool enabled)
    : enabled_(enabled && ::isatty(STDERR_FILENO) != 0), start_(std::chrono::steady_clock::now()), last_(start_) {}

ProgressLine::~ProgressLine() { finish(); }

void ProgressLine::update(double fraction, std::uint64_t done_bytes, const std::string& note) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (drawn_ && now - last_ < std::chrono::milliseconds(200) && fraction < 1.0) return;
  last_ = now;
  const double secs = std::chrono::duration<double>(now - start_).count();
  const double rate = secs > 0 ? static_cast<double>(done_bytes) / secs : 0;
  const double eta = fraction > 0 ? secs * (1 - fraction) / fraction : 0;
  std::fprintf(stderr, "\r\033[K%5.1f%%  %s/s  ETA %.0fs  %s", 100.0 * fraction,
               format_bytes(static_cast<std::uint64_t>(rate)).c_str(), eta, note.c_str());
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressLine::finish() {
  if (enabled_ && drawn_) {
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
  }
  drawn_ = false;
}

std::string version_string() {
  return std::string("brickfmt ") + brickfmt::library_version() + " (format " +
         std::to_string(brickfmt::kFormatVersionMajor) + "." + std::to_string(brickfmt::kFormatVersionMinor) + ")";
}

int report_failure(const char* tool, const brickfmt::Status& s) {
  std::fprintf(stderr, "%s: error: %s\n", tool, s.message().c_str());
  return exit_code_for(s);
}

}  // namespace brickcli
