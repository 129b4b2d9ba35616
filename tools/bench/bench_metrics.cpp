#include "bench_metrics.hpp"

#include <cmath>
#include <limits>

#include "cli_common.hpp"

namespace brickbench {

double ghost_overhead_formula(const brickfmt::Vec3u& inner, std::uint32_t ghost) {
  double r = 1;
  for (int a = 0; a < 3; ++a) r *= double(inner[a] + 2 * ghost) / double(inner[a]);
  return r;
}

double ghost_overhead_measured(std::span<const brickfmt::LevelGeometry> levels, const brickfmt::Vec3u& inner,
                               std::uint32_t ghost) {
  double stored = 0, in = 0;
  for (const auto& level : levels) {
    const brickfmt::Vec3u& g = level.brick_grid;
    for (std::uint64_t z = 0; z < g[2]; ++z)
      for (std::uint64_t y = 0; y < g[1]; ++y)
        for (std::uint64_t x = 0; x < g[0]; ++x) {
          const brickfmt::Vec3u pos{x, y, z};
          stored += double(brickfmt::product(brickfmt::brick_stored_dims(level.dims, inner, ghost, pos)));
          in += double(brickfmt::brick_inner_box(level.dims, inner, pos).voxels());
        }
  }
  return in > 0 ? stored / in : 1;
}

DataError compare_data(std::span<const float> lossless, std::span<const float> lossy, double range) {
  DataError e;
  double sum = 0;
  std::uint64_t n = 0;
  const std::size_t count = std::min(lossless.size(), lossy.size());
  for (std::size_t i = 0; i < count; ++i) {
    const float a = lossless[i], b = lossy[i];
    if (std::isnan(a) && std::isnan(b)) continue;
    if (std::isinf(a) && a == b) continue;
    const double d = std::abs(double(a) - double(b));
    if (!(d == d)) {  // one NaN, or ±Inf against a finite value
      e.max_abs = std::numeric_limits<double>::infinity();
      ++n;
      sum = std::numeric_limits<double>::infinity();
      continue;
    }
    e.max_abs = std::max(e.max_abs, d);
    sum += d * d;
    ++n;
  }
  const double rmse = n ? std::sqrt(sum / double(n)) : 0;
  e.psnr_db = rmse == 0 ? std::numeric_limits<double>::infinity() : 20 * std::log10((range > 0 ? range : 1) / rmse);
  return e;
}

Recommendation recommend(std::span<const Candidate> c, double size_budget, double time_budget) {
  // Ties on the first key go to the second, then to the first candidate.
  auto faster = [&](std::size_t a, std::size_t b) {
    return c[a].render_ms < c[b].render_ms || (c[a].render_ms == c[b].render_ms && c[a].file_bytes < c[b].file_bytes);
  };
  auto smaller = [&](std::size_t a, std::size_t b) {
    return c[a].file_bytes < c[b].file_bytes || (c[a].file_bytes == c[b].file_bytes && c[a].render_ms < c[b].render_ms);
  };
  auto keep_best = [](std::optional<std::size_t>& best, std::size_t i, auto better) {
    if (!best || better(i, *best)) best = i;
  };
  Recommendation r;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (c[i].file_bytes <= size_budget) keep_best(r.fastest_within_size, i, faster);
    if (c[i].render_ms <= time_budget) keep_best(r.smallest_within_time, i, smaller);
  }
  return r;
}

std::optional<double> parse_budget(const std::string& text, double reference, bool is_size) {
  if (text.empty()) return std::nullopt;
  if (text.back() == 'x' || text.back() == 'X') {
    char* end = nullptr;
    const std::string num = text.substr(0, text.size() - 1);
    const double f = std::strtod(num.c_str(), &end);
    if (num.empty() || *end != '\0' || !(f > 0) || !std::isfinite(f)) return std::nullopt;
    return f * reference;
  }
  if (is_size) {
    auto b = brickcli::parse_size(text);
    if (!b || *b == 0) return std::nullopt;
    return double(*b);
  }
  std::string num = text;
  if (num.size() > 2 && num.substr(num.size() - 2) == "ms") num.resize(num.size() - 2);
  char* end = nullptr;
  const double ms = std::strtod(num.c_str(), &end);
  if (num.empty() || *end != '\0' || !(ms > 0) || !std::isfinite(ms)) return std::nullopt;
  return ms;
}

}  // namespace brickbench
