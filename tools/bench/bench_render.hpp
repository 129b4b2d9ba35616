// Rendering a camera path through the viewer's library (RenderSession): each
// view to convergence from the bricks already paged, then steady re-renders;
// the bricks it paged are recorded (what the read measurement replays).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "brickfmt/status.hpp"
#include "camera.hpp"
#include "raycaster.hpp"
#include "volume_setup.hpp"

namespace brickbench {

struct RenderConfig {
  std::uint32_t width = 1920, height = 1080;
  std::string tf = "grey";
  brickview::RenderSettings settings;
  std::uint32_t steady_frames = 3;
  std::uint64_t pool_bytes = std::uint64_t{1} << 30;
};

// rotation: `n` azimuths of a full turn (30° + 360° i / n, elevation 20°);
// zoom-in: `n` views from zoom 0.5 to 4, geometric steps, azimuth 30° (one view: zoom 1).
std::vector<brickview::CameraSpec> rotation_views(std::uint32_t n, const RenderConfig& c);
std::vector<brickview::CameraSpec> zoom_in_views(std::uint32_t n, const RenderConfig& c);

struct BrickId {
  std::size_t level = 0;
  brickfmt::Vec3u pos{0, 0, 0};
};

struct SequenceResult {
  double steady_ms = 0;                 // median over the views of each view's median steady frame
  double frames_per_view = 0;           // mean frames to convergence
  double converge_ms = 0;               // all views, paging included
  std::uint64_t working_set_bytes = 0;  // median over the views (float bytes in the pool)
  std::uint64_t dataset_bytes = 0;      // every brick of the source as float
  bool converged = true;
  std::vector<BrickId> bricks;  // every brick the source delivered, first request first
  brickview::Image first_image;
};

// Errors: those of open_volume, the transfer function and the session.
brickfmt::Result<SequenceResult> render_sequence(const brickview::VolumeOpenOptions& volume,
                                                 const std::vector<brickview::CameraSpec>& views,
                                                 const RenderConfig& config);

}  // namespace brickbench
