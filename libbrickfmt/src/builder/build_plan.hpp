// A resolved build: the complete file description and encoding settings,
// validated once, from which the cascade and the assembler work.
#pragma once

#include <cstdint>
#include <vector>

#include "brickfmt/builder.hpp"
#include "builder/brick_encoder.hpp"

namespace brickfmt::detail {

struct BuildPlan {
  FileDescription desc;
  EncodeSettings encode;
  std::vector<std::uint64_t> level_first_record;
  std::uint64_t record_count = 0;
  unsigned threads = 1;
  std::uint64_t memory_budget = 0;
  std::uint64_t working_bytes = 0;        // fixed buffers; staging gets the rest of the budget
  std::vector<SubBrickShape> sub_bricks;  // validated, without duplicates
};

// resolve_build_options, then the file description and encoder settings from the
// resolved options. Errors: kInvalidArgument.
Result<BuildPlan> resolve_build_plan(const VolumeDesc& volume, const BuildOptions& options);

// estimate_build_memory for options resolve_build_options returned.
std::uint64_t estimate_resolved_memory(const VolumeDesc& volume, const BuildOptions& resolved);

// Slots in a level's plane window: the z extent of a brick with ghosts, at
// least 2 (the non-mean filters read the previous plane from it), at most nz.
std::uint64_t ring_capacity(const Vec3u& level_dims, const Vec3u& brick_inner, std::uint32_t ghost);

}  // namespace brickfmt::detail
