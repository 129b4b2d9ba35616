#include "core/api_errors.hpp"

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <new>
#include <stdexcept>

namespace brickfmt::detail {

void fail_precondition(const std::string& what) {
  std::fprintf(stderr, "brickfmt: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

Status status_from_exception(const char* where) noexcept {
  ErrorCode code = ErrorCode::kInternal;
  std::string what;
  try {
    try {
      throw;
    } catch (const std::bad_alloc&) {
      code = ErrorCode::kOutOfMemory;
      what = "out of memory";
    } catch (const std::length_error& e) {
      code = ErrorCode::kOutOfMemory;
      what = std::string("out of memory (") + e.what() + ")";
    } catch (const std::exception& e) {
      what = std::string("unexpected exception: ") + e.what();
    } catch (...) {
      what = "unexpected exception";
    }
    return Status(code, std::string(where) + ": " + what);
  } catch (...) {
    // Not even the message fits: a short one needs no allocation.
    return Status(code, code == ErrorCode::kOutOfMemory ? "out of memory" : "internal");
  }
}

}  // namespace brickfmt::detail
