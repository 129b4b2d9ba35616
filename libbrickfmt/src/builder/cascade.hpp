// The one-pass cascade: reads level-0 slices from the source in z order,
// keeps each level's plane window, cuts brick rows as soon as their planes
// (with ghosts) are present, and feeds downsampled planes to the next level.
#pragma once

#include <vector>

#include "brickfmt/builder.hpp"
#include "builder/brick_stager.hpp"
#include "builder/build_plan.hpp"

namespace brickfmt::detail {

struct CascadeResult {
  std::vector<BrickRecord> records;                     // plan order: level 0 first, scanline
  std::vector<std::vector<LevelHistogram>> histograms;  // [level][component]
  std::vector<SubBrickStats> sub_brick_stats;           // one per plan.sub_bricks
  std::vector<BrickLoss> losses;                        // per record, with lossy settings (else empty)
};

Result<CascadeResult> run_cascade(SlabSource& source, const BuildPlan& plan, BrickStager& stager,
                                  const BuildProgressCallback& progress);

}  // namespace brickfmt::detail
