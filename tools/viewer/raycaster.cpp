#include "raycaster.hpp"

#include <tbb/blocked_range2d.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "ray_sampling.hpp"

namespace brickview {
using namespace detail;
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

void add(FrameCounters& a, const FrameCounters& b) {
  a.rays += b.rays;
  a.samples += b.samples;
  a.bricks_skipped += b.bricks_skipped;
  a.rays_missing += b.rays_missing;
  a.reports += b.reports;
  a.report_failures += b.report_failures;
}

// Exit distance of a ray from box [lo, hi] (the ray is inside or entering it).
double box_exit(const V3& eye, const V3& dir, const V3& lo, const V3& hi) {
  double t = kInf;
  for (int a = 0; a < 3; ++a) {
    if (dir[a] > 0)
      t = std::min(t, (hi[a] - eye[a]) / dir[a]);
    else if (dir[a] < 0)
      t = std::min(t, (lo[a] - eye[a]) / dir[a]);
  }
  return t;
}

template <class Body>
void for_each_tile(std::uint32_t w, std::uint32_t h, Body&& body) {
  tbb::parallel_for(tbb::blocked_range2d<std::uint32_t>(0, h, 16, 0, w, 16), [&](const auto& r) {
    for (std::uint32_t y = r.rows().begin(); y < r.rows().end(); ++y)
      for (std::uint32_t x = r.cols().begin(); x < r.cols().end(); ++x) body(x, y);
  });
}
}  // namespace

VolumeScene::VolumeScene(const brickfmt::FileDescription& d, std::span<const brickfmt::LevelGeometry> levels,
                         const brickfmt::Vec3u& inner, std::uint32_t ghost, const RenderSettings& s) {
  const brickfmt::LevelGeometry& l0 = levels.front();
  const double min0 = std::min({l0.spacing[0], l0.spacing[1], l0.spacing[2]});
  for (int a = 0; a < 3; ++a) {
    lo_[a] = l0.origin[a] - 0.5 * l0.spacing[a];
    hi_[a] = l0.origin[a] + (static_cast<double>(l0.dims[a]) - 0.5) * l0.spacing[a];
  }
  (void)d;
  for (const brickfmt::LevelGeometry& lv : levels) {
    LevelFrame f;
    for (int a = 0; a < 3; ++a) {
      f.origin[a] = lv.origin[a];
      f.spacing[a] = lv.spacing[a];
      f.inv_spacing[a] = 1 / lv.spacing[a];
      f.dims[a] = static_cast<std::int64_t>(lv.dims[a]);
      f.inner[a] = static_cast<std::int64_t>(inner[a]);
      f.grid[a] = static_cast<std::int64_t>(lv.brick_grid[a]);
    }
    f.ghost = ghost;
    const double mins = std::min({lv.spacing[0], lv.spacing[1], lv.spacing[2]});
    f.step = mins / s.rate;
    f.ratio = static_cast<float>(f.step / min0);
    frames_.push_back(f);
  }
}

bool VolumeScene::clip(const V3& eye, const V3& dir, double* t0, double* t1) const {
  double near = 0, far = kInf;
  for (int a = 0; a < 3; ++a) {
    if (dir[a] == 0) {
      if (eye[a] < lo_[a] || eye[a] > hi_[a]) return false;
      continue;
    }
    double ta = (lo_[a] - eye[a]) / dir[a], tb = (hi_[a] - eye[a]) / dir[a];
    if (ta > tb) std::swap(ta, tb);
    near = std::max(near, ta);
    far = std::min(far, tb);
  }
  if (!(near < far)) return false;
  *t0 = near;
  *t1 = far;
  return true;
}

// ---------------------------------------------------------------- guided

namespace detail {

// A ray's state between frames: where it resumes and what it carries.
struct GuidedRay {
  Accum acc;
  double t_base = 0;  // samples at t_base + i × step(level)
  std::uint64_t i = 0;
  std::int32_t level = 0;
  std::uint8_t status = 0;  // 0 marching, 1 done, 2 outside the volume
};

}  // namespace detail

struct GuidedRenderer::RayStore {
  std::vector<GuidedRay> rays;
  std::vector<Accum> shown;  // what the last frame displayed (for --classify)
};

namespace {
std::vector<brickfmt::LevelGeometry> levels_of(const brickfmt::BrickSource& source) {
  std::vector<brickfmt::LevelGeometry> v;
  for (std::size_t k = 0; k < source.level_count(); ++k) v.push_back(source.level(k));
  return v;
}

// Samples from t until a brick's exit: at least one (the point lies in, or on the face of, the brick).
std::uint64_t samples_to_exit(double t, double t_exit, double step) {
  const double n = std::ceil((t_exit - t) / step);
  return n >= 1 ? static_cast<std::uint64_t>(n) : 1;
}
}  // namespace

GuidedRenderer::GuidedRenderer(const brickfmt::BrickSource& source, const TransferFunction& tf, const RenderSettings& s,
                               RequestStrategy strategy)
    : source_(source),
      tf_(tf),
      settings_(s),
      strategy_(strategy),
      scene_(source.description(), levels_of(source), source.brick_inner(), source.ghost(), s),
      selector_(levels_of(source)),
      rays_(std::make_shared<RayStore>()) {}

void GuidedRenderer::begin_view(const Camera& camera) {
  camera_ = camera;
  const double per_t = camera.pixel_angle() * std::exp2(settings_.lod_bias);
  level_end_t_.assign(scene_.level_count(), kInf);
  for (std::size_t k = 0; k + 1 < scene_.level_count(); ++k) level_end_t_[k] = selector_.threshold(k + 1) / per_t;
  auto& rays = rays_->rays;
  rays.assign(std::size_t{camera.width} * camera.height, GuidedRay{});
  rays_->shown.assign(rays.size(), Accum{});
  for_each_tile(camera.width, camera.height, [&](std::uint32_t x, std::uint32_t y) {
    GuidedRay& r = rays[std::size_t{y} * camera.width + x];
    const V3 dir = camera.direction(x + 0.5, y + 0.5);
    double t0, t1;
    if (!scene_.clip(camera.eye, dir, &t0, &t1)) {
      r.status = 2;
      return;
    }
    r.t_base = t0 + 0.5 * scene_.level(0).step;
    r.level = 0;
  });
}

bool GuidedRenderer::finished() const {
  for (const GuidedRay& r : rays_->rays)
    if (r.status == 0) return false;
  return true;
}

namespace detail {

// One frame's march of the guided renderer's rays (Algorithm 1): per sample the
// level of detail, per brick empty (skip), resident (sample) or missing (report,
// fall back to the finest coarser resident level). The steps are defined inline
// so that the compiler folds them back into one loop, as fast as one function.
class FrameMarch {
 public:
  FrameMarch(const GuidedRenderer& r, const brickfmt::BrickPool& pool, brickfmt::MissingBrickSet& missing,
             brickfmt::MissingBrickSet* first_missing)
      : r_(r),
        pool_(pool),
        missing_(missing),
        first_missing_(first_missing),
        per_t_(r.camera_.pixel_angle() * std::exp2(r.settings_.lod_bias)) {}

  // Marches `ray` (direction `dir`) as far as the resident bricks allow. Returns
  // the integral this frame shows; `ray` becomes where the next frame resumes: its
  // first missing brick, or done.
  Accum march(GuidedRay& ray, const V3& dir, FrameCounters& fc) const;

 private:
  // What the march carries from brick to brick.
  struct State {
    GuidedRay work;
    bool missed = false;
    GuidedRay resume;  // valid when missed
  };
  // A resident brick to sample: its level, position and data, and where sampling stops.
  struct Resident {
    const float* data = nullptr;
    std::size_t level = 0;
    brickfmt::Vec3u pos{0, 0, 0};
    double t_end = 0;
  };

  double brick_exit(const brickfmt::LevelGeometry& lg, const brickfmt::Vec3u& pos, const V3& dir) const;
  bool brick_is_empty(const brickfmt::BrickRange& range, const Accum& acc) const;
  void report(std::size_t k, std::uint64_t idx, FrameCounters& fc) const;
  Resident find_resident(std::size_t k, const brickfmt::LevelGeometry& lg, const brickfmt::Vec3u& pos, const V3& p,
                         const V3& dir, double t_end, State& st, FrameCounters& fc) const;
  bool sample_brick(const Resident& res, const V3& dir, double t, double step, GuidedRay& work) const;

  const GuidedRenderer& r_;
  const brickfmt::BrickPool& pool_;
  brickfmt::MissingBrickSet& missing_;
  brickfmt::MissingBrickSet* first_missing_;
  double per_t_;  // footprint per unit of ray distance (the level-of-detail bias applied)
};

inline double FrameMarch::brick_exit(const brickfmt::LevelGeometry& lg, const brickfmt::Vec3u& pos,
                                     const V3& dir) const {
  V3 lo, hi;
  brickfmt::brick_world_box(lg, r_.source_.brick_inner(), pos, &lo, &hi);
  return box_exit(r_.camera_.eye, dir, lo, hi);
}

// Empty under the transfer function (DVR), unable to raise the maximum (MIP), or
// without the isovalue in its range (iso): nothing in the brick can change the pixel.
inline bool FrameMarch::brick_is_empty(const brickfmt::BrickRange& range, const Accum& acc) const {
  switch (r_.settings_.mode) {
    case RenderMode::kDvr:
      return r_.tf_.max_alpha(range.min, range.max) <= 0;
    case RenderMode::kMip:
      return !(range.max > acc.mip);
    case RenderMode::kIso: {
      const double iso = static_cast<float>(r_.settings_.iso);  // take_sample compares in float
      return !(range.min <= iso && iso <= range.max);
    }
  }
  return false;
}

inline void FrameMarch::report(std::size_t k, std::uint64_t idx, FrameCounters& fc) const {
  ++fc.reports;
  if (!missing_.insert(brickfmt::pack_brick_key(k, idx))) ++fc.report_failures;
}

// The brick to sample at p: level k's when resident; else (Algorithm 1, line 6) the
// finest coarser resident level's (the coarsest is pinned), reporting the missing
// ones; no data when nothing is resident there.
inline FrameMarch::Resident FrameMarch::find_resident(std::size_t k, const brickfmt::LevelGeometry& lg,
                                                      const brickfmt::Vec3u& pos, const V3& p, const V3& dir,
                                                      double t_end, State& st, FrameCounters& fc) const {
  const std::uint64_t idx = brickfmt::brick_scanline_index(lg.brick_grid, pos);
  Resident res{pool_.lookup(k, idx), k, pos, t_end};
  if (res.data) return res;
  report(k, idx, fc);
  if (!st.missed) {
    st.missed = true;
    st.resume = st.work;
    if (first_missing_) (void)first_missing_->insert(brickfmt::pack_brick_key(k, idx));
  }
  for (std::size_t kk = k + 1; kk < r_.scene_.level_count(); ++kk) {
    const brickfmt::LevelGeometry& cg = r_.source_.level(kk);
    const brickfmt::Vec3u cp = brickfmt::brick_containing(cg, r_.source_.brick_inner(), p);
    const std::uint64_t cidx = brickfmt::brick_scanline_index(cg.brick_grid, cp);
    res.data = pool_.lookup(kk, cidx);
    if (res.data) {
      res.level = kk;
      res.pos = cp;
      res.t_end = std::min(res.t_end, brick_exit(cg, cp, dir));
      return res;
    }
    if (r_.strategy_ == RequestStrategy::kGreedy) report(kk, cidx, fc);
  }
  return res;
}

// Samples the resident brick from t on the ray's lattice until res.t_end. True when the ray is done.
inline bool FrameMarch::sample_brick(const Resident& res, const V3& dir, double t, double step, GuidedRay& work) const {
  const LevelFrame& uf = r_.scene_.level(res.level);
  const brickfmt::Vec3u sd = r_.source_.brick_dims(res.level, res.pos);
  const Grid g{res.data,
               static_cast<std::int64_t>(sd[0]),
               static_cast<std::int64_t>(sd[1]),
               static_cast<std::int64_t>(sd[2]),
               static_cast<std::int64_t>(res.pos[0]) * uf.inner[0] - uf.ghost,
               static_cast<std::int64_t>(res.pos[1]) * uf.inner[1] - uf.ghost,
               static_cast<std::int64_t>(res.pos[2]) * uf.inner[2] - uf.ghost};
  const V3& eye = r_.camera_.eye;
  do {
    double uv[3];
    to_voxel(uf, eye + dir * t, uv);
    if (take_sample(work.acc, g, uf, uv, eye, dir, t, r_.tf_, r_.settings_)) return true;
    ++work.i;
    t = work.t_base + static_cast<double>(work.i) * step;
  } while (t < res.t_end);
  return false;
}

Accum FrameMarch::march(GuidedRay& ray, const V3& dir, FrameCounters& fc) const {
  const V3& eye = r_.camera_.eye;
  double t0, t1;
  r_.scene_.clip(eye, dir, &t0, &t1);
  State st{ray, false, {}};
  GuidedRay& work = st.work;
  bool done = false;
  while (!done) {
    double step = r_.scene_.level(work.level).step;
    double t = work.t_base + static_cast<double>(work.i) * step;
    if (t >= t1) break;
    const std::size_t k = std::min(r_.selector_.select(t * per_t_), r_.scene_.level_count() - 1);
    if (static_cast<std::int32_t>(k) != work.level) {  // the level changes: a new lattice from here
      work.level = static_cast<std::int32_t>(k);
      work.t_base = t;
      work.i = 0;
      step = r_.scene_.level(k).step;
    }
    const V3 p = eye + dir * t;
    const brickfmt::LevelGeometry& lg = r_.source_.level(k);
    const brickfmt::Vec3u pos = brickfmt::brick_containing(lg, r_.source_.brick_inner(), p);
    const double t_brick = brick_exit(lg, pos, dir);
    const brickfmt::BrickRange range = r_.source_.range(k, pos, r_.settings_.component);
    if (brick_is_empty(range, work.acc)) {
      const std::uint64_t skip = samples_to_exit(t, t_brick, step);
      if (r_.settings_.mode == RenderMode::kIso) {
        // Every sample in the brick lies on one side of the isovalue: the
        // last one is stood in for by the range, so a crossing into the next
        // brick is still found (the hit's position is then approximate).
        work.acc.prev = static_cast<float>(range.min);
        work.acc.prev_t = t + static_cast<double>(skip - 1) * step;
      }
      work.i += skip;
      ++work.acc.skipped;
      ++fc.bricks_skipped;
      continue;
    }
    const Resident res = find_resident(k, lg, pos, p, dir, std::min({t_brick, t1, r_.level_end_t_[k]}), st, fc);
    if (!res.data) {  // nothing resident here at all: skip the brick unseen
      work.i += samples_to_exit(t, t_brick, step);
      continue;
    }
    done = sample_brick(res, dir, t, step, work);
  }
  fc.samples += work.acc.samples - ray.acc.samples;
  if (st.missed) {
    ++fc.rays_missing;
    ray = st.resume;
  } else {
    ray = work;
    ray.status = 1;
  }
  return work.acc;
}

}  // namespace detail

FrameCounters GuidedRenderer::render_frame(const brickfmt::BrickPool& pool, brickfmt::MissingBrickSet& missing,
                                           brickfmt::MissingBrickSet* first_missing, Image& out) {
  out.resize(camera_.width, camera_.height);
  tbb::combinable<FrameCounters> counters;
  const FrameMarch frame(*this, pool, missing, first_missing);
  auto& rays = rays_->rays;
  for_each_tile(camera_.width, camera_.height, [&](std::uint32_t px, std::uint32_t py) {
    const std::size_t pixel = std::size_t{py} * camera_.width + px;
    GuidedRay& ray = rays[pixel];
    if (ray.status == 0) {
      FrameCounters& fc = counters.local();
      ++fc.rays;
      rays_->shown[pixel] = frame.march(ray, camera_.direction(px + 0.5, py + 0.5), fc);
    } else {
      rays_->shown[pixel] = ray.acc;
    }
    resolve(rays_->shown[pixel], tf_, settings_, &out.rgb[pixel * 3]);
  });
  FrameCounters total;
  counters.combine_each([&](const FrameCounters& c) { add(total, c); });
  return total;
}

void GuidedRenderer::classify(Image& out) const {
  out.resize(camera_.width, camera_.height);
  std::uint32_t most = 1;
  for (const Accum& a : rays_->shown) most = std::max(most, a.samples);
  for (std::size_t p = 0; p < rays_->shown.size(); ++p) {
    const Accum& a = rays_->shown[p];
    float* c = &out.rgb[p * 3];
    const float dense = 0.35f + 0.65f * static_cast<float>(a.samples) / static_cast<float>(most);
    if (rays_->rays[p].status == 2) {
      c[0] = c[1] = c[2] = 0;
    } else if (a.samples == 0) {  // only empty space: skipped
      c[0] = 0.1f, c[1] = 0.2f, c[2] = 0.8f;
    } else if (a.saturated) {  // terminated early
      c[0] = 0.1f, c[1] = dense, c[2] = 0.1f;
    } else {  // sampled to the exit
      c[0] = dense, c[1] = 0.15f, c[2] = 0.1f;
    }
  }
}

// ---------------------------------------------------------------- reference

ReferenceRenderer::ReferenceRenderer(const brickfmt::FileDescription& d,
                                     std::span<const brickfmt::LevelGeometry> levels, std::vector<float> level0,
                                     const TransferFunction& tf, const RenderSettings& s)
    : scene_(d, levels.first(1), levels.front().dims, 0, s), voxels_(std::move(level0)), tf_(tf), settings_(s) {}

FrameCounters ReferenceRenderer::render(const Camera& camera, Image& out) const {
  out.resize(camera.width, camera.height);
  const LevelFrame& lf = scene_.level(0);
  const Grid g{voxels_.data(), lf.dims[0], lf.dims[1], lf.dims[2], 0, 0, 0};
  tbb::combinable<FrameCounters> counters;
  for_each_tile(camera.width, camera.height, [&](std::uint32_t px, std::uint32_t py) {
    float* rgb = &out.rgb[(std::size_t{py} * camera.width + px) * 3];
    const V3 dir = camera.direction(px + 0.5, py + 0.5);
    double t0, t1;
    Accum acc;
    if (scene_.clip(camera.eye, dir, &t0, &t1)) {
      ++counters.local().rays;
      const double base = t0 + 0.5 * lf.step;
      for (std::uint64_t i = 0;; ++i) {
        const double t = base + static_cast<double>(i) * lf.step;
        if (t >= t1) break;
        double v[3];
        to_voxel(lf, camera.eye + dir * t, v);
        if (take_sample(acc, g, lf, v, camera.eye, dir, t, tf_, settings_)) break;
      }
      counters.local().samples += acc.samples;
    }
    resolve(acc, tf_, settings_, rgb);
  });
  FrameCounters total;
  counters.combine_each([&](const FrameCounters& c) { add(total, c); });
  return total;
}

}  // namespace brickview
