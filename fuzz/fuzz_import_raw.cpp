// The raw importer with a fixed description (raw has no header: the options are
// its description), from one in-memory file (importer_input.hpp): 9 x 7 x 5
// big-endian int16 after 16 header bytes to skip, so the size check, the offset and
// the byte swap of every slab are what it exercises.
#include "importer_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  brickconv::ImportOptions options;
  options.dims = brickfmt::Vec3u{9, 7, 5};
  options.type = brickfmt::VoxelType::kI16;
  options.big_endian = true;
  options.offset = 16;
  return brickfmt_fuzz::fuzz_import("raw", data, size, options);
}
