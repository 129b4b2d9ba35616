// Opening a .brick file for rendering: the brick source (stored bricks, or
// small ones served by the rebricker), the value range and rescale the
// transfer function is placed with. Shared by brick-view and brick-bench.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "brickfmt/brick_source.hpp"
#include "transfer_function.hpp"

namespace brickview {

struct VolumeOpenOptions {
  std::string path;
  brickfmt::Vec3u serve_inner{0, 0, 0};  // 0: the stored bricks; else the rebricker serves this inner size
  int serve_ghost = -1;                  // rebricker ghost; -1: the file's
  std::uint64_t cache_bytes = std::uint64_t{512} << 20;  // the rebricker's cache of stored bricks
  std::uint32_t component = 0;
};

struct OpenedVolume {
  std::unique_ptr<brickfmt::Reader> reader;
  std::unique_ptr<brickfmt::BrickCache> cache;
  std::unique_ptr<brickfmt::RebrickedView> view;
  std::unique_ptr<brickfmt::BrickSource> source;
  double slope = 1, intercept = 0;  // physical = stored × slope + intercept
  double lo = 0, hi = 1;            // finite stored value range of the component in level 0
  bool served_by_rebricker() const { return view != nullptr; }
};

// Errors: those of Reader::open and RebrickedView::create; kInvalidArgument (component).
brickfmt::Result<std::unique_ptr<OpenedVolume>> open_volume(const VolumeOpenOptions& options);

// `tf`: a preset name or a file path. `range`: stored values the normalized
// domain spans (default: the data's range).
brickfmt::Result<TransferFunction> make_transfer_function(const OpenedVolume& v, const std::string& tf,
                                                          std::optional<std::pair<double, double>> range);

}  // namespace brickview
