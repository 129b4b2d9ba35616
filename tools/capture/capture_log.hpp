// The interposer's messages: "brick-capture[PID]: ..." on stderr, or appended to the file
// BRICK_CAPTURE's log= names, each line one write() of the C library's own (never through
// the interposer's hooks, never through stdio, whose buffers belong to the program).
#pragma once

#include <string>

namespace brickcapture {

void open_log(const std::string& path);  // "" keeps stderr; on failure: stderr, and says so
void log_line(const std::string& message) noexcept;

}  // namespace brickcapture
