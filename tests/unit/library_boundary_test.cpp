// The public tests run against the shared library itself, not a copy of its code: the
// library's entry points resolve into libbrickfmt.so (docs/ARCHITECTURE.md, Build targets).
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <string>

#include "brickfmt/version.hpp"

namespace {

TEST(LibraryBoundary, PublicTestsUseTheSharedLibrary) {
  Dl_info info{};
  ASSERT_NE(dladdr(reinterpret_cast<void*>(&brickfmt::library_version), &info), 0);
  ASSERT_NE(info.dli_fname, nullptr);
  EXPECT_NE(std::string(info.dli_fname).find("libbrickfmt.so"), std::string::npos) << info.dli_fname;
}

}  // namespace
