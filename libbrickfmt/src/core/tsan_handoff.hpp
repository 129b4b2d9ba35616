// Hand-offs between TBB tasks made visible to ThreadSanitizer. Debian's oneTBB is not
// built with TSan, so the happens-before of a parallel loop's join is invisible: memory a
// worker wrote and the calling thread then reads (a per-thread histogram merged after
// each row) looks racy. Those reports are suppressed (their stacks pass through libtbb),
// but TSan keeps every suppressed address and searches that list on each new report, so a
// 16-bit histogram (65536 bins per thread, per row) made the TSan tests quadratic —
// minutes per test. A release where a task ends and an acquire where the data is taken
// over (and the reverse) give TSan the edge TBB's join already guarantees.
// Outside a TSan build both are nothing.
#pragma once

#if defined(__SANITIZE_THREAD__)
#include <sanitizer/tsan_interface.h>
#endif

namespace brickfmt::detail {

inline void tsan_release(const void* p) {
#if defined(__SANITIZE_THREAD__)
  __tsan_release(const_cast<void*>(p));
#else
  (void)p;
#endif
}

inline void tsan_acquire(const void* p) {
#if defined(__SANITIZE_THREAD__)
  __tsan_acquire(const_cast<void*>(p));
#else
  (void)p;
#endif
}

}  // namespace brickfmt::detail
