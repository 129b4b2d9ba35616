// The nrrd importer's header parse and slab reads, from one in-memory file
// (importer_input.hpp).
#include "importer_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return brickfmt_fuzz::fuzz_import("nrrd", data, size, {});
}
