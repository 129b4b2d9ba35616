// What every fuzz target checks, through the public API only (so that a target
// linking the shared library -- the importer targets -- can use it as well as one
// linking brickfmt_internal): that an error is a value with a message and an
// expected code, and an allocation meter for the documented memory limits.
#pragma once

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define BRICKFMT_FUZZ_METER 1
#include <sanitizer/allocator_interface.h>
#endif
#endif

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "brickfmt/status.hpp"

namespace brickfmt_fuzz {

// Stops the fuzzer with a message: libFuzzer records the input as a crash.
[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what.c_str());
  std::abort();
}

// An error must be a value with a message and one of the codes an untrusted
// input may give (never kOk without a value, never kInternal).
inline void check_error(const brickfmt::Status& s, const char* where) {
  if (s.is_ok()) return;
  if (s.message().empty()) fail(std::string(where) + ": error without a message");
  switch (s.code()) {
    case brickfmt::ErrorCode::kCorrupt:
    case brickfmt::ErrorCode::kUnsupported:
    case brickfmt::ErrorCode::kInvalidArgument:
    case brickfmt::ErrorCode::kOutOfMemory:
      return;
    default:
      fail(std::string(where) + ": unexpected error code " + brickfmt::error_code_name(s.code()) + ": " + s.message());
  }
}

// Live and peak bytes allocated through malloc/new (ASan's allocator hooks see
// every allocation, the codec libraries' included). Without ASan (the coverage
// build) it measures nothing and checks nothing.
#ifndef BRICKFMT_FUZZ_METER
class AllocMeter {
 public:
  static void install() {}
  static void start() {}
  static void expect_at_most(std::uint64_t, const std::string&) {}
};
#else
class AllocMeter {
 public:
  static void install() {
    static bool done = false;
    if (!done) __sanitizer_install_malloc_and_free_hooks(&on_malloc, &on_free);
    done = true;
  }
  // Starts measuring: peak() is then the most bytes live at once above the current level.
  static void start() {
    base().store(live().load());
    peak_ref().store(live().load());
  }
  static std::uint64_t peak() { return peak_ref().load() - base().load(); }
  // Fails when the peak since start() exceeded `limit`.
  static void expect_at_most(std::uint64_t limit, const std::string& what) {
    if (peak() > limit) {
      fail(what + " allocated " + std::to_string(peak()) + " bytes at once, above its documented limit of " +
           std::to_string(limit));
    }
  }

 private:
  static std::atomic<std::int64_t>& live() {
    static std::atomic<std::int64_t> v{0};
    return v;
  }
  static std::atomic<std::int64_t>& base() {
    static std::atomic<std::int64_t> v{0};
    return v;
  }
  static std::atomic<std::int64_t>& peak_ref() {
    static std::atomic<std::int64_t> v{0};
    return v;
  }
  static void on_malloc(const volatile void*, std::size_t size) {
    const std::int64_t now = live().fetch_add(static_cast<std::int64_t>(size)) + static_cast<std::int64_t>(size);
    std::int64_t p = peak_ref().load();
    while (now > p && !peak_ref().compare_exchange_weak(p, now)) {
    }
  }
  static void on_free(const volatile void* ptr) {
    live().fetch_sub(static_cast<std::int64_t>(__sanitizer_get_allocated_size(const_cast<const void*>(ptr))));
  }
};
#endif

}  // namespace brickfmt_fuzz
