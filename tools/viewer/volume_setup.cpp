#include "volume_setup.hpp"

#include <cmath>
#include <filesystem>
#include <limits>

namespace brickview {
using brickfmt::Result;

namespace {
double metadata_number(const brickfmt::Metadata& m, const char* key, double fallback) {
  const std::string* s = brickfmt::find_metadata(m, key);
  if (!s) return fallback;
  try {
    const double v = std::stod(*s);
    return std::isfinite(v) ? v : fallback;
  } catch (...) {
    return fallback;
  }
}

// Finite min/max of component c over level 0: from the brick records, or,
// where those hold ±Inf, from the finite bins of the level histogram.
std::pair<double, double> finite_range(const brickfmt::Reader& r, std::uint32_t c) {
  const brickfmt::VoxelType type = r.description().volume.type;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  bool infinite = false;
  for (const brickfmt::BrickRecord& b : r.bricks(0)) {
    const double a = brickfmt::scalar_to_double(type, b.min[c]), z = brickfmt::scalar_to_double(type, b.max[c]);
    if (std::isnan(a) || std::isnan(z)) continue;
    if (!std::isfinite(a) || !std::isfinite(z)) infinite = true;
    if (std::isfinite(a)) lo = std::min(lo, a);
    if (std::isfinite(z)) hi = std::max(hi, z);
  }
  if (infinite) {
    const brickfmt::LevelHistogram& h = r.histogram(0, c);
    for (std::size_t i = 0; i < h.counts.size(); ++i) {
      if (h.counts[i] == 0) continue;
      brickfmt::ScalarBits blo, bhi;
      brickfmt::histogram_bin_range(type, h.first_bin + static_cast<std::uint32_t>(i), &blo, &bhi);
      const double a = brickfmt::scalar_to_double(type, blo), z = brickfmt::scalar_to_double(type, bhi);
      if (std::isfinite(a)) lo = std::min(lo, a);
      if (std::isfinite(z)) hi = std::max(hi, z);
    }
  }
  if (!(lo <= hi)) lo = 0, hi = 1;  // nothing finite at all (only NaN or Inf): any range will do
  return {lo, hi};
}
}  // namespace

Result<std::unique_ptr<OpenedVolume>> open_volume(const VolumeOpenOptions& o) {
  auto v = std::make_unique<OpenedVolume>();
  BRICKFMT_ASSIGN_OR_RETURN(brickfmt::Reader r, brickfmt::Reader::open(o.path));
  v->reader = std::make_unique<brickfmt::Reader>(std::move(r));
  const brickfmt::FileDescription& d = v->reader->description();
  if (o.component >= d.volume.components)
    return brickfmt::invalid_argument("--component " + std::to_string(o.component) + ": the file has " +
                                      std::to_string(d.volume.components) + " component(s)");
  if (o.serve_inner[0] != 0) {
    v->cache = std::make_unique<brickfmt::BrickCache>(*v->reader, o.cache_bytes, brickfmt::CachePolicy::kFrameAware);
    const std::uint32_t g = o.serve_ghost < 0 ? d.ghost : static_cast<std::uint32_t>(o.serve_ghost);
    BRICKFMT_ASSIGN_OR_RETURN(brickfmt::RebrickedView view,
                              brickfmt::RebrickedView::create(*v->cache, o.serve_inner, g));
    v->view = std::make_unique<brickfmt::RebrickedView>(std::move(view));
    v->source = brickfmt::make_rebricked_source(*v->view, *v->cache);
  } else {
    v->source = brickfmt::make_stored_source(*v->reader);
  }
  const brickfmt::Metadata& m = d.volume.metadata;
  if (!brickfmt::find_metadata(m, "rescale_applied")) {
    v->slope = metadata_number(m, "rescale_slope", 1);
    v->intercept = metadata_number(m, "rescale_intercept", 0);
    if (v->slope == 0) v->slope = 1;
  }
  std::tie(v->lo, v->hi) = finite_range(*v->reader, o.component);
  return v;
}

Result<TransferFunction> make_transfer_function(const OpenedVolume& v, const std::string& tf,
                                                std::optional<std::pair<double, double>> range) {
  Result<TfSpec> spec = tf_preset(tf);
  if (!spec.is_ok()) {
    std::error_code ec;
    if (!std::filesystem::exists(tf, ec)) return spec.status();  // neither a preset nor a file
    spec = load_tf_file(tf);
    if (!spec.is_ok()) return spec.status();
  }
  const auto [lo, hi] = range ? *range : std::pair{v.lo, v.hi};
  return TransferFunction::create(*spec, lo, hi, v.slope, v.intercept);
}

}  // namespace brickview
