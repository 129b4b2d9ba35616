#include "series_frames.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "volume_setup.hpp"

namespace brickview {

brickfmt::Status select_steps(const brickfmt::SeriesManifest& series, std::optional<std::int64_t> step, unsigned frames,
                              std::vector<const brickfmt::SeriesStep*>* out) {
  out->clear();
  if (step) {
    const brickfmt::SeriesStep* s = brickfmt::find_series_step(series, *step);
    if (!s)
      return brickfmt::invalid_argument("--step " + std::to_string(*step) + ": " + series.path + " has no such step");
    out->push_back(s);
    return brickfmt::Status::ok();
  }
  if (series.steps.empty()) return brickfmt::invalid_argument(series.path + " lists no steps yet");
  if (frames > 1) {
    return brickfmt::invalid_argument(
        "with a series the frames are its steps (one view each); for a turn of one "
        "step give --step K --frames N");
  }
  for (const brickfmt::SeriesStep& s : series.steps) out->push_back(&s);
  return brickfmt::Status::ok();
}

brickfmt::Result<std::pair<double, double>> series_value_range(const brickfmt::SeriesManifest& series,
                                                               const std::vector<const brickfmt::SeriesStep*>& steps,
                                                               std::uint32_t component) {
  double lo = INFINITY, hi = -INFINITY;
  for (const brickfmt::SeriesStep* s : steps) {
    VolumeOpenOptions o;
    o.path = brickfmt::series_step_path(series, *s);
    o.component = component;
    BRICKFMT_ASSIGN_OR_RETURN(auto v, open_volume(o));
    lo = std::min(lo, v->lo);
    hi = std::max(hi, v->hi);
  }
  if (!(hi > lo)) hi = lo + 1;  // constant over every step: any range that holds it
  return std::pair{lo, hi};
}

std::string numbered_step(const std::string& path, std::int64_t step) {
  if (path.empty()) return path;
  const std::filesystem::path p(path);
  char num[32];
  std::snprintf(num, sizeof num, "-%04lld", static_cast<long long>(step));
  return (p.parent_path() / (p.stem().string() + num + p.extension().string())).string();
}

ViewRequest step_request(const ViewRequest& q, const brickfmt::SeriesManifest& series, const brickfmt::SeriesStep& step,
                         bool numbered) {
  ViewRequest one = q;
  one.input = one.volume.path = brickfmt::series_step_path(series, step);
  one.step.reset();
  if (numbered) {
    one.out.image = numbered_step(q.out.image, step.step);
    one.out.stats = numbered_step(q.out.stats, step.step);
    one.out.classify = numbered_step(q.out.classify, step.step);
  }
  return one;
}

}  // namespace brickview
