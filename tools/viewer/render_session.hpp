// One ray-guided rendering run: a pool and a missing-brick set over a brick
// source, views rendered frame by frame until no ray misses a brick, and the
// numbers of every frame (what --stats writes and brick-bench reads).
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "brickfmt/ray_guidance.hpp"
#include "camera.hpp"
#include "raycaster.hpp"

namespace brickview {

struct SessionOptions {
  std::uint64_t pool_bytes = std::uint64_t{1} << 30;
  brickfmt::CachePolicy policy = brickfmt::CachePolicy::kFrameAware;
  RequestStrategy strategy = RequestStrategy::kGreedy;
  std::size_t missing_capacity = 16384;  // entries of the missing-brick set
  std::uint32_t max_frames = 500;        // per view
  // After a view converges, render it this many times more with every brick it
  // needs resident: the steady per-frame time (what Table 3.1 of the dissertation reports).
  std::uint32_t steady_frames = 0;
};

struct FrameRecord {
  std::uint32_t view = 0, frame = 0;
  double render_ms = 0, page_ms = 0;
  FrameCounters rays;
  std::uint64_t requested = 0;  // distinct bricks in the set after the frame
  brickfmt::PageReport page;
  std::uint64_t pool_bytes = 0, pool_bricks = 0;
};

struct ViewRecord {
  std::uint32_t view = 0;
  CameraSpec camera;
  std::uint32_t frames = 0;  // frames rendered; converged means the last one missed nothing
  bool converged = false;
  double ms = 0;
  std::uint64_t samples = 0;
  std::uint64_t working_set_bricks = 0, working_set_bytes = 0;
  double steady_ms = 0;  // median of the steady frames (0 without them)
};

class RenderSession {
 public:
  RenderSession(const brickfmt::BrickSource& source, const TransferFunction& tf, const RenderSettings& settings,
                const SessionOptions& options);
  // Pins the coarsest level. Errors: kOutOfMemory, and the source's.
  brickfmt::Status init();
  // Renders one view until it converges (or max_frames); `image` gets the
  // last frame. `on_frame` sees every frame (for --progress-frames).
  brickfmt::Result<ViewRecord> render_view(
      const CameraSpec& spec, Image& image,
      const std::function<brickfmt::Status(std::uint32_t, const Image&)>& on_frame);
  const std::vector<FrameRecord>& frames() const { return frames_; }
  // What init() paged in: the pinned coarsest level.
  const brickfmt::PageReport& pinned() const { return pinned_; }
  const brickfmt::BrickPool& pool() const { return *pool_; }
  const GuidedRenderer& renderer() const { return *renderer_; }

 private:
  const brickfmt::BrickSource& source_;
  SessionOptions options_;
  std::unique_ptr<brickfmt::BrickPool> pool_;
  std::unique_ptr<brickfmt::MissingBrickSet> missing_, first_missing_;
  std::unique_ptr<GuidedRenderer> renderer_;
  std::vector<FrameRecord> frames_;
  brickfmt::PageReport pinned_;
  std::uint32_t views_ = 0;
};

}  // namespace brickview
