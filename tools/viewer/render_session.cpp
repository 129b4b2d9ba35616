#include "render_session.hpp"

#include <algorithm>
#include <chrono>

namespace brickview {
namespace {
double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

RenderSession::RenderSession(const brickfmt::BrickSource& source, const TransferFunction& tf,
                             const RenderSettings& settings, const SessionOptions& options)
    : source_(source),
      options_(options),
      pool_(std::make_unique<brickfmt::BrickPool>(source, settings.component, options.pool_bytes, options.policy)),
      missing_(std::make_unique<brickfmt::MissingBrickSet>(options.missing_capacity)),
      first_missing_(std::make_unique<brickfmt::MissingBrickSet>(options.missing_capacity)),
      renderer_(std::make_unique<GuidedRenderer>(source, tf, settings, options.strategy)) {}

brickfmt::Status RenderSession::init() {
  const brickfmt::SourceCounters before = source_.counters();
  BRICKFMT_RETURN_IF_ERROR(pool_->pin_coarsest());
  const brickfmt::SourceCounters after = source_.counters();
  pinned_.paged = pinned_.requested = pool_->resident_bricks();
  pinned_.pool_bytes_paged = pool_->resident_bytes();
  pinned_.bytes_read = after.bytes_read - before.bytes_read;
  pinned_.bytes_decoded = after.bytes_decoded - before.bytes_decoded;
  return brickfmt::Status::ok();
}

brickfmt::Result<ViewRecord> RenderSession::render_view(
    const CameraSpec& spec, Image& image,
    const std::function<brickfmt::Status(std::uint32_t, const Image&)>& on_frame) {
  const VolumeScene& scene = renderer_->scene();
  const Camera camera = make_camera(spec, scene.lo(), scene.hi());
  ViewRecord view;
  view.view = views_++;
  view.camera = spec;
  const std::uint32_t first_frame = pool_->frame();
  const auto start = std::chrono::steady_clock::now();
  renderer_->begin_view(camera);
  for (std::uint32_t f = 0; f < options_.max_frames; ++f) {
    FrameRecord rec;
    rec.view = view.view;
    rec.frame = f;
    auto t = std::chrono::steady_clock::now();
    rec.rays = renderer_->render_frame(*pool_, *missing_, first_missing_.get(), image);
    rec.render_ms = ms_since(t);
    view.samples += rec.rays.samples;
    ++view.frames;
    if (on_frame) BRICKFMT_RETURN_IF_ERROR(on_frame(f, image));
    // What rays wait for first, then the rest finest level first (a ray's own
    // level is the finest it reports; greedy requests add coarser ones).
    const auto finest_first = [](std::uint64_t a, std::uint64_t b) {
      return brickfmt::brick_key_level(a) < brickfmt::brick_key_level(b);
    };
    std::vector<std::uint64_t> keys = first_missing_->drain();
    std::vector<std::uint64_t> rest = missing_->drain();
    std::stable_sort(keys.begin(), keys.end(), finest_first);
    std::stable_sort(rest.begin(), rest.end(), finest_first);
    keys.insert(keys.end(), rest.begin(), rest.end());
    std::vector<std::uint64_t> distinct = keys;  // a first miss may be missing from the other set
    std::sort(distinct.begin(), distinct.end());
    rec.requested = static_cast<std::uint64_t>(std::unique(distinct.begin(), distinct.end()) - distinct.begin());
    t = std::chrono::steady_clock::now();
    BRICKFMT_ASSIGN_OR_RETURN(rec.page, pool_->page_in(keys));
    rec.page_ms = ms_since(t);
    rec.pool_bytes = pool_->resident_bytes();
    rec.pool_bricks = pool_->resident_bricks();
    pool_->end_frame();
    frames_.push_back(rec);
    if (rec.rays.rays_missing == 0) {
      view.converged = true;
      break;
    }
    // Rays resume where data first lacked, so every brick paged in lets some
    // ray go further; nothing paged in means nothing can (a brick larger than the pool).
    if (rec.page.paged == 0) break;
  }
  view.ms = ms_since(start);
  view.working_set_bricks = pool_->touched_bricks(first_frame);
  view.working_set_bytes = pool_->touched_bytes(first_frame);
  if (view.converged && options_.steady_frames > 0) {
    std::vector<double> times;
    Image scratch;
    for (std::uint32_t i = 0; i < options_.steady_frames; ++i) {
      renderer_->begin_view(camera);
      const auto t = std::chrono::steady_clock::now();
      const FrameCounters c = renderer_->render_frame(*pool_, *missing_, first_missing_.get(), scratch);
      times.push_back(ms_since(t));
      (void)missing_->drain();
      (void)first_missing_->drain();
      pool_->end_frame();
      if (c.rays_missing != 0) break;  // the pool could not keep the view's bricks: no steady state
    }
    std::sort(times.begin(), times.end());
    view.steady_ms = times[times.size() / 2];
  }
  return view;
}

}  // namespace brickview
