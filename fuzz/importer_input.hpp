// What the importer targets share: the input is one file of one format, handed
// to the importer from memory (brickconv::open_volume_in_memory, the byte-source
// seam: no importer target opens a file), then read slab by slab within bounded
// limits (a damaged header may claim any size). An error must be a value with a
// message, and open + read must stay within kImportPeakBytes of live allocations.
// With BRICKFMT_FUZZ_PRINT=1 in the environment a target prints what it opened or
// the error (to replay a seed or a finding: scripts/fuzz.sh import_nrrd 0 FILE).
//
//   extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
//     return brickfmt_fuzz::fuzz_import("nrrd", data, size, {});
//   }
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <string>
#include <string_view>

#include "fuzz_checks.hpp"
#include "volume_input.hpp"

namespace brickfmt_fuzz {

// A slab and a whole volume the targets read at most (read_every_slab refuses
// larger ones before it allocates): small, so that an input stays fast.
inline constexpr std::uint64_t kImportSlabBytes = std::uint64_t{4} << 20;
inline constexpr std::uint64_t kImportVolumeBytes = std::uint64_t{16} << 20;
// Live bytes at once while opening and reading, beyond the input: the slab buffer,
// an importer's decoded slices or chunks (a volume's worth at most) and the
// libraries' own state (HDF5's chunk cache, OpenImageIO's and GDCM's buffers).
inline constexpr std::uint64_t kImportPeakBytes = std::uint64_t{64} << 20;

// The codes an importer may give for bad bytes: check_error's, and kIo (a
// header naming a detached file that is not among the in-memory files).
inline void check_import_error(const brickfmt::Status& s, const char* where) {
  if (!s.is_ok() && s.code() == brickfmt::ErrorCode::kIo && !s.message().empty()) return;
  check_error(s, where);
}

inline void print_import(const std::string& what, const brickfmt::Status& s, const brickfmt::VolumeDesc* d) {
  static const bool on = std::getenv("BRICKFMT_FUZZ_PRINT") != nullptr;
  if (!on) return;
  if (!s.is_ok()) {
    std::fprintf(stderr, "%s: %s: %s\n", what.c_str(), brickfmt::error_code_name(s.code()), s.message().c_str());
  } else if (d) {
    std::fprintf(stderr, "%s: %llu x %llu x %llu, %u x %s\n", what.c_str(), (unsigned long long)d->dims[0],
                 (unsigned long long)d->dims[1], (unsigned long long)d->dims[2], d->components,
                 brickfmt::voxel_type_name(d->type));
  }
}

inline int fuzz_import(std::string_view format, const std::uint8_t* data, std::size_t size,
                       const brickconv::ImportOptions& options) {
  AllocMeter::install();
  const auto bytes = std::span(reinterpret_cast<const std::byte*>(data), size);
  const std::uint64_t limit = kImportPeakBytes + 2 * std::uint64_t{size};  // the in-memory file is a copy
  const std::string what = "importing " + std::string(format);
  AllocMeter::start();
  {
    auto in = brickconv::open_volume_in_memory(format, bytes, options);
    print_import(what + " (open)", in.status(), in ? &(*in)->describe() : nullptr);
    if (!in) {
      AllocMeter::expect_at_most(limit, what + " (open)");
      check_import_error(in.status(), "open_volume_in_memory");
      return 0;
    }
    const brickfmt::VolumeDesc& d = (*in)->describe();
    if (d.components == 0) fail(what + ": a volume of zero components");
    const brickfmt::Status s = brickconv::read_every_slab(**in, kImportSlabBytes, kImportVolumeBytes);
    print_import(what + " (read)", s, nullptr);
    check_import_error(s, "read_every_slab");
    (void)(*in)->warnings();
  }
  AllocMeter::expect_at_most(limit, what);
  return 0;
}

}  // namespace brickfmt_fuzz
