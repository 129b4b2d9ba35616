// The tests of internals link the static brickfmt_internal and nothing that brings the shared
// library along: one copy of the library's code in the process (docs/ARCHITECTURE.md).
#include <gtest/gtest.h>
#include <link.h>

#include <string>

namespace {

int find_shared_library(struct dl_phdr_info* info, std::size_t, void* found) {
  if (info->dlpi_name && std::string(info->dlpi_name).find("libbrickfmt.so") != std::string::npos) {
    *static_cast<std::string*>(found) = info->dlpi_name;
  }
  return 0;
}

TEST(LibraryBoundary, InternalTestsDoNotLoadTheSharedLibrary) {
  std::string found;
  dl_iterate_phdr(find_shared_library, &found);
  EXPECT_EQ(found, "") << "libbrickfmt.so is loaded next to brickfmt_internal";
}

}  // namespace
