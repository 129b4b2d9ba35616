// Errors as values. Every fallible library call returns Status or Result<T>;
// the message says what went wrong and where (file, level, brick, byte offset).
//
//   brickfmt::Result<brickfmt::Reader> r = brickfmt::Reader::open("ct.brick");
//   if (!r) { std::cerr << r.status().message() << "\n"; return exit_code(r.status()); }
//
// No library function that returns Status or Result lets an exception out:
// std::bad_alloc becomes kOutOfMemory, anything else kInternal. Misusing the API
// (value() of an error, a level or brick index outside the file) is a bug in the
// caller, not an error of the data: it stops the program with a message naming
// the call, instead of undefined behaviour or an exception.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>

#include "brickfmt/export.hpp"

namespace brickfmt {

// Pinned numeric values: tools map them to exit codes, never reorder.
enum class ErrorCode : std::uint8_t {
  kOk = 0,
  kInvalidArgument = 1,  // a caller's option or parameter is out of range
  kIo = 2,               // the operating system refused a read, write, open, rename
  kCorrupt = 3,          // a file's bytes contradict the spec (checksum, bounds, magic)
  kUnsupported = 4,      // valid but not handled here (e.g. a newer major version)
  kOutOfMemory = 5,      // the memory budget cannot hold what is needed
  kCancelled = 6,        // a progress callback asked to stop
  kInternal = 7,         // a bug: an invariant did not hold
};

BRICKFMT_API const char* error_code_name(ErrorCode code);

class Status;
namespace detail {
// Prints "brickfmt: <what>" and aborts: a caller broke a documented precondition.
[[noreturn]] BRICKFMT_API void fail_precondition(const std::string& what);
}  // namespace detail

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status ok() { return {}; }
  bool is_ok() const { return code_ == ErrorCode::kOk; }
  explicit operator bool() const { return is_ok(); }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // Prefixes context ("reading level 2 brick (3,1,0): ") to the message.
  Status with_context(const std::string& context) const {
    if (is_ok()) return *this;
    return Status(code_, context + message_);
  }

 private:
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
};

inline Status invalid_argument(std::string m) { return {ErrorCode::kInvalidArgument, std::move(m)}; }
inline Status io_error(std::string m) { return {ErrorCode::kIo, std::move(m)}; }
inline Status corrupt(std::string m) { return {ErrorCode::kCorrupt, std::move(m)}; }
inline Status unsupported(std::string m) { return {ErrorCode::kUnsupported, std::move(m)}; }
inline Status out_of_memory(std::string m) { return {ErrorCode::kOutOfMemory, std::move(m)}; }
inline Status cancelled(std::string m) { return {ErrorCode::kCancelled, std::move(m)}; }
inline Status internal_error(std::string m) { return {ErrorCode::kInternal, std::move(m)}; }

// A value or the error that prevented it; never both, never neither. A Result
// made from an OK Status (which has no value to give) holds kInternal instead.
// value(), * and -> on an error stop the program (detail::fail_precondition):
// test is_ok() first.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}         // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) {  // NOLINT: implicit by design
    if (status_.is_ok()) status_ = Status(ErrorCode::kInternal, "a Result was made from an OK status without a value");
  }

  bool is_ok() const { return value_.has_value(); }
  explicit operator bool() const { return is_ok(); }
  const Status& status() const { return status_; }
  T& value() & { return checked(); }
  const T& value() const& { return checked(); }
  T&& value() && { return std::move(checked()); }
  T* operator->() { return &checked(); }
  const T* operator->() const { return &checked(); }
  T& operator*() & { return checked(); }
  const T& operator*() const& { return checked(); }

 private:
  T& checked() {
    if (!value_) detail::fail_precondition("value() of a Result that holds an error: " + status_.message());
    return *value_;
  }
  const T& checked() const {
    if (!value_) detail::fail_precondition("value() of a Result that holds an error: " + status_.message());
    return *value_;
  }
  std::optional<T> value_;
  Status status_;
};

}  // namespace brickfmt

#define BRICKFMT_CONCAT_INNER(a, b) a##b
#define BRICKFMT_CONCAT(a, b) BRICKFMT_CONCAT_INNER(a, b)

// Returns the Status from the enclosing function when it is not ok.
#define BRICKFMT_RETURN_IF_ERROR(expr)                      \
  do {                                                      \
    ::brickfmt::Status brickfmt_status_ = (expr);           \
    if (!brickfmt_status_.is_ok()) return brickfmt_status_; \
  } while (0)

#define BRICKFMT_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                                   \
  if (!tmp.is_ok()) return tmp.status();               \
  lhs = std::move(tmp).value()

// BRICKFMT_ASSIGN_OR_RETURN(auto x, make_x()); — declares x or returns the error.
#define BRICKFMT_ASSIGN_OR_RETURN(lhs, expr) \
  BRICKFMT_ASSIGN_OR_RETURN_IMPL(BRICKFMT_CONCAT(brickfmt_result_, __LINE__), lhs, expr)
