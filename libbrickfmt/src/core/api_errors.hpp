// The library's API boundary (library-internal): no exception leaves a function
// that returns Status or Result. Public functions that can allocate are written as
// function-try-blocks ending in
//   } catch (...) { return detail::status_from_exception("Reader::open"); }
// and misuse of an accessor stops the program through check_precondition.
#pragma once

#include <string>

#include "brickfmt/status.hpp"

namespace brickfmt::detail {

// The active exception as a Status: std::bad_alloc (and std::length_error, an
// allocation too large to ask for) is kOutOfMemory, anything else kInternal.
// Call only inside a catch block.
Status status_from_exception(const char* where) noexcept;

// Stops the program with "brickfmt: <function>: <what>" when `ok` is false.
inline void check_precondition(bool ok, const char* function, const char* what) {
  if (!ok) fail_precondition(std::string(function) + ": " + what);
}

}  // namespace brickfmt::detail
