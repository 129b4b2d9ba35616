// The ray caster of brick-view: the ray-guided renderer (dissertation ch. 3,
// Algorithm 1) over a BrickPool, and a brute-force reference that marches
// every ray through level 0 held whole in memory. Both take their samples at
// the same positions with the same arithmetic, so where the guided renderer
// uses level 0 the two agree exactly (given a ghost shell wide enough for the
// stencil: 1 voxel for trilinear sampling, 2 for shading gradients).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "brickfmt/brick_source.hpp"
#include "brickfmt/ray_guidance.hpp"
#include "camera.hpp"
#include "transfer_function.hpp"

namespace brickview {

enum class RenderMode { kDvr, kMip, kIso };
enum class RequestStrategy {
  kGreedy,  // Algorithm 2: a ray reports every missing level down to the one it falls back to
  kGlobal,  // Algorithm 3: a ray reports only the level it needs
};

struct RenderSettings {
  RenderMode mode = RenderMode::kDvr;
  bool shading = false;  // Phong from central differences (always on for kIso)
  double iso = 0;        // stored value of the isosurface (kIso)
  double rate = 1;       // samples per voxel of the level sampled
  double lod_bias = 0;   // footprint × 2^bias picks the level: > 0 coarser and faster, < 0 finer
  double early_termination = 0.99;
  std::uint32_t component = 0;
};

struct Image {
  std::uint32_t width = 0, height = 0;
  std::vector<float> rgb;  // row-major from the top, 0..1
  void resize(std::uint32_t w, std::uint32_t h) {
    width = w;
    height = h;
    rgb.assign(std::size_t{w} * h * 3, 0.f);
  }
};

struct FrameCounters {
  std::uint64_t rays = 0;  // rays marched this frame (finished ones are not re-marched)
  std::uint64_t samples = 0;
  std::uint64_t bricks_skipped = 0;  // empty under the transfer function
  std::uint64_t rays_missing = 0;    // rays that lacked a brick at the level they needed
  std::uint64_t reports = 0;         // insertions into the missing-brick set
  std::uint64_t report_failures = 0;
};

// What the ray of a pixel met, for --classify (the dissertation's Figure 3.3).
enum class RayClass : std::uint8_t { kOutside, kSkippedOnly, kSaturated, kDense };

// Per-level geometry both renderers sample with.
struct LevelFrame {
  V3 origin{}, spacing{}, inv_spacing{};
  std::array<std::int64_t, 3> dims{}, inner{}, grid{};
  std::int64_t ghost = 0;
  double step = 1;  // world units between samples
  float ratio = 1;  // step in level-0 voxels (opacity correction exponent)
};

// The shared part: world box, per-level frames, and shading/compositing.
class VolumeScene {
 public:
  VolumeScene(const brickfmt::FileDescription& d, std::span<const brickfmt::LevelGeometry> levels,
              const brickfmt::Vec3u& inner, std::uint32_t ghost, const RenderSettings& s);
  const V3& lo() const { return lo_; }
  const V3& hi() const { return hi_; }
  const LevelFrame& level(std::size_t k) const { return frames_[k]; }
  std::size_t level_count() const { return frames_.size(); }
  // Entry and exit of a ray through the level-0 box; false if it misses.
  bool clip(const V3& eye, const V3& dir, double* t0, double* t1) const;

 private:
  V3 lo_{}, hi_{};
  std::vector<LevelFrame> frames_;
};

namespace detail {
class FrameMarch;
}

class GuidedRenderer {
 public:
  GuidedRenderer(const brickfmt::BrickSource& source, const TransferFunction& tf, const RenderSettings& s,
                 RequestStrategy strategy);
  // A new view: every ray starts again from where it enters the volume.
  void begin_view(const Camera& camera);
  // One frame: marches every unfinished ray, reporting missing bricks; `out`
  // shows the frame (finished rays, plus the coarser fallback where data was missing).
  // `first_missing` (may be null) gets each ray's first missing brick — the
  // one it waits for — so that a pager can load those first: with a pool
  // smaller than the bricks reported, paging others could starve every ray.
  FrameCounters render_frame(const brickfmt::BrickPool& pool, brickfmt::MissingBrickSet& missing,
                             brickfmt::MissingBrickSet* first_missing, Image& out);
  bool finished() const;  // no ray waits for a brick
  void classify(Image& out) const;
  const VolumeScene& scene() const { return scene_; }

 private:
  friend class detail::FrameMarch;  // marches the rays of one frame
  const brickfmt::BrickSource& source_;
  const TransferFunction& tf_;
  RenderSettings settings_;
  RequestStrategy strategy_;
  VolumeScene scene_;
  brickfmt::LevelSelector selector_;
  Camera camera_;
  std::vector<double> level_end_t_;  // ray distance at which level k + 1 becomes acceptable
  struct RayStore;
  std::shared_ptr<RayStore> rays_;
};

// Ground truth: no bricks, no cache, no guidance; level 0 everywhere.
class ReferenceRenderer {
 public:
  ReferenceRenderer(const brickfmt::FileDescription& d, std::span<const brickfmt::LevelGeometry> levels,
                    std::vector<float> level0, const TransferFunction& tf, const RenderSettings& s);
  FrameCounters render(const Camera& camera, Image& out) const;

 private:
  VolumeScene scene_;
  std::vector<float> voxels_;
  const TransferFunction& tf_;
  RenderSettings settings_;
};

}  // namespace brickview
