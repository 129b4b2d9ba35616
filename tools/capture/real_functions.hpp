// The C library's own functions behind the ones the interposer defines, found with
// dlsym(RTLD_NEXT) on first use (a hook can run before the interposer's constructor: other
// libraries' constructors write too) and cached. Nothing here allocates or does I/O.
#pragma once

#include <dlfcn.h>

#include <atomic>

namespace brickcapture {

template <class F>
F real_function(std::atomic<void*>& slot, const char* name) {
  void* f = slot.load(std::memory_order_acquire);
  if (!f) {
    f = ::dlsym(RTLD_NEXT, name);
    slot.store(f, std::memory_order_release);
  }
  return reinterpret_cast<F>(f);
}

// REAL(write)(fd, buf, n): the next definition of `write` after this library's.
#define BRICK_REAL(name)                                                  \
  ([]() {                                                                 \
    static std::atomic<void*> slot{nullptr};                              \
    return ::brickcapture::real_function<decltype(&::name)>(slot, #name); \
  }())

}  // namespace brickcapture
