// Library errors as Python exceptions: one class per brickfmt::ErrorCode, all
// derived from brickfmt.Error (and from the matching built-in where there is one:
// ValueError, OSError, MemoryError), each with the library's numeric `code`.
#pragma once

#include <pybind11/pybind11.h>

#include <exception>
#include <utility>

#include "brickfmt/status.hpp"

namespace brickpy {

// Thrown by check(); pybind11 turns it into the exception class of its code.
class StatusError : public std::exception {
 public:
  explicit StatusError(brickfmt::Status status) : status_(std::move(status)) {}
  const char* what() const noexcept override { return status_.message().c_str(); }
  const brickfmt::Status& status() const { return status_; }

 private:
  brickfmt::Status status_;
};

inline void check(const brickfmt::Status& s) {
  if (!s.is_ok()) throw StatusError(s);
}

template <class T>
T take(brickfmt::Result<T>&& r) {
  if (!r.is_ok()) throw StatusError(r.status());
  return std::move(r).value();
}

// Creates the exception classes in `m` and registers the translation.
void register_errors(pybind11::module_& m);
// For a second extension module: translates to the classes `core` created.
void use_errors_of(const pybind11::module_& core);

}  // namespace brickpy
