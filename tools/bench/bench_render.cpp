#include "bench_render.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <set>

#include "cli_common.hpp"
#include "render_session.hpp"

namespace brickbench {
namespace {

// A BrickSource that remembers which bricks were read through it.
class RecordingSource final : public brickfmt::BrickSource {
 public:
  explicit RecordingSource(const brickfmt::BrickSource& inner) : inner_(inner) {}
  const brickfmt::FileDescription& description() const override { return inner_.description(); }
  std::size_t level_count() const override { return inner_.level_count(); }
  const brickfmt::LevelGeometry& level(std::size_t k) const override { return inner_.level(k); }
  const brickfmt::Vec3u& brick_inner() const override { return inner_.brick_inner(); }
  std::uint32_t ghost() const override { return inner_.ghost(); }
  brickfmt::BrickRange range(std::size_t k, const brickfmt::Vec3u& pos, std::uint32_t c) const override {
    return inner_.range(k, pos, c);
  }
  brickfmt::Status read_brick(std::size_t k, const brickfmt::Vec3u& pos, std::uint32_t c,
                              std::span<float> out) const override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (seen_.insert({k, pos[0], pos[1], pos[2]}).second) order_.push_back({k, pos});
    }
    return inner_.read_brick(k, pos, c, out);
  }
  brickfmt::SourceCounters counters() const override { return inner_.counters(); }
  std::vector<BrickId> bricks() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return order_;
  }

 private:
  const brickfmt::BrickSource& inner_;
  mutable std::mutex mutex_;
  mutable std::set<std::array<std::uint64_t, 4>> seen_;
  mutable std::vector<BrickId> order_;
};

// The rotation's first view: the default camera (azimuth 30°, elevation 20°) at the render size.
brickview::CameraSpec first_view(const RenderConfig& c) {
  brickview::CameraSpec s;
  s.width = c.width;
  s.height = c.height;
  return s;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

std::vector<brickview::CameraSpec> rotation_views(std::uint32_t n, const RenderConfig& c) {
  return brickview::orbit_path(first_view(c), n);
}

std::vector<brickview::CameraSpec> zoom_in_views(std::uint32_t n, const RenderConfig& c) {
  brickview::CameraSpec start = first_view(c);
  start.zoom = n > 1 ? 0.5 : 1;  // one view: the rotation's first
  return brickview::zoom_path(start, 4, n);
}

brickfmt::Result<SequenceResult> render_sequence(const brickview::VolumeOpenOptions& volume,
                                                 const std::vector<brickview::CameraSpec>& views,
                                                 const RenderConfig& config) {
  BRICKFMT_ASSIGN_OR_RETURN(auto vol, brickview::open_volume(volume));
  BRICKFMT_ASSIGN_OR_RETURN(brickview::TransferFunction tf,
                            brickview::make_transfer_function(*vol, config.tf, std::nullopt));
  brickview::RenderSettings rs = config.settings;
  RecordingSource source(*vol->source);
  brickview::SessionOptions so;
  so.pool_bytes = config.pool_bytes;
  so.steady_frames = config.steady_frames;
  brickview::RenderSession session(source, tf, rs, so);
  BRICKFMT_RETURN_IF_ERROR(session.init());
  SequenceResult r;
  std::vector<double> steady, ws;
  double frames = 0;
  brickview::Image image;
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (brickcli::interrupted()) return brickfmt::cancelled("interrupted");
    BRICKFMT_ASSIGN_OR_RETURN(brickview::ViewRecord v, session.render_view(views[i], image, nullptr));
    if (i == 0) r.first_image = image;
    steady.push_back(v.steady_ms);
    ws.push_back(double(v.working_set_bytes));
    frames += v.frames;
    r.converge_ms += v.ms;
    r.converged = r.converged && v.converged;
  }
  r.steady_ms = median(steady);
  r.frames_per_view = views.empty() ? 0 : frames / double(views.size());
  r.working_set_bytes = static_cast<std::uint64_t>(median(ws));
  r.dataset_bytes = session.pool().total_bytes();
  r.bricks = source.bricks();
  return r;
}

}  // namespace brickbench
