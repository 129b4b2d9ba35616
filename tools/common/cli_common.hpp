// Conventions shared by the command-line tools: sizes like "512MiB", exit
// codes that mean something, Ctrl-C that cancels cleanly, progress on a terminal.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"

namespace brickcli {

// Exit codes (also printed by every tool's --help).
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,      // a check failed (--check-levels found a mismatch, a view did not converge)
  kExitUsage = 2,        // bad command line or option value
  kExitIo = 3,           // the OS refused a read or write
  kExitCorrupt = 4,      // an input file is malformed, truncated or damaged
  kExitUnsupported = 5,  // valid input that this version does not handle
  kExitMemory = 6,       // the memory budget is too small
  kExitInternal = 70,    // a bug
  kExitCancelled = 130,  // interrupted (Ctrl-C, SIGTERM)
};
int exit_code_for(const brickfmt::Status& s);
// Prints "TOOL: error: MESSAGE" on stderr and returns the exit code for it.
int report_failure(const char* tool, const brickfmt::Status& s);
inline constexpr const char* kExitCodeHelp =
    "Exit codes: 0 ok, 1 check failed (--check-levels; brick-view: a view did not converge), 2 usage,\n"
    "3 I/O error, 4 corrupt or damaged input (also --verify finding damage), 5 unsupported,\n"
    "6 memory budget too small, 70 internal error, 130 interrupted.";

// "512MiB", "2GiB", "1.5G", "4096", "64k" (k/M/G/T, with or without "iB"/"B",
// binary multiples). nullopt on anything else.
std::optional<std::uint64_t> parse_size(std::string_view text);
std::string format_bytes(std::uint64_t bytes);  // "1.23 GiB"
// "64" → 64,64,64; "64,64,32" → as given.
std::optional<brickfmt::Vec3u> parse_vec3u(std::string_view text, bool allow_scalar);
std::optional<brickfmt::Vec3d> parse_vec3d(std::string_view text, bool allow_scalar);

// SIGINT/SIGTERM set a flag instead of killing the process, so work in progress
// can stop and remove its temporary files.
void install_interrupt_handler();
bool interrupted();

// Progress on stderr when it is a terminal and not --quiet: a single updating line.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled);
  ~ProgressLine();
  bool enabled() const { return enabled_; }
  // fraction in [0,1]; `done_bytes` for the throughput.
  void update(double fraction, std::uint64_t done_bytes, const std::string& note);
  void finish();

 private:
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

// "brickfmt LIBRARY-VERSION (format MAJOR.MINOR)": the library's version and the
// format version it writes, both read from the library (never spelled out here).
std::string version_string();

}  // namespace brickcli
