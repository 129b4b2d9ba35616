// The one interface the builder reads volumes through: a description, then
// z-slabs on request. Importers (tools/converter/importers/) implement it; so do
// the synthetic sources and anything a caller wants to convert from memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "brickfmt/export.hpp"
#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"

namespace brickfmt {

class BRICKFMT_API SlabSource {
 public:
  virtual ~SlabSource() = default;

  // The volume. Valid for the lifetime of the source; dims, type and components
  // never change after construction.
  virtual const VolumeDesc& describe() const = 0;

  // Fills `out` with slices [z0, z0 + nz) of the whole x-y extent: x fastest,
  // components interleaved, native little-endian scalars.
  // out.size() == dims.x * dims.y * nz * voxel_bytes(). The builder asks for
  // slabs in increasing z, each exactly once, so sources may stream.
  // Errors: kIo (read failed), kCorrupt (input shorter or malformed), kCancelled.
  virtual Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) = 0;
};

}  // namespace brickfmt
