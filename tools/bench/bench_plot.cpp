#include "bench_plot.hpp"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

namespace brickbench {
namespace {

constexpr int kWidth = 960, kHeight = 600;
constexpr int kLeft = 100, kRight = 220, kTop = 56, kBottom = 76;
const float kBlack[3] = {0.f, 0.f, 0.f};
const float kGrey[3] = {0.85f, 0.85f, 0.85f};
const float kPalette[][3] = {{0.12f, 0.47f, 0.71f}, {0.89f, 0.10f, 0.11f}, {0.17f, 0.63f, 0.17f},
                             {1.00f, 0.50f, 0.05f}, {0.58f, 0.40f, 0.74f}, {0.55f, 0.34f, 0.29f},
                             {0.89f, 0.47f, 0.76f}, {0.50f, 0.50f, 0.50f}};

// 1, 2, 5 × 10^k steps, about `n` of them over [lo, hi].
std::vector<double> nice_ticks(double lo, double hi, int n) {
  const double span = hi - lo;
  const double raw = span / n;
  const double mag = std::pow(10, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  std::vector<double> t;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step)
    t.push_back(std::abs(v) < step * 1e-9 ? 0 : v);
  return t;
}

std::string tick_text(double v) {
  char buf[32];
  if (v != 0 && (std::abs(v) >= 1e5 || std::abs(v) < 1e-3))
    std::snprintf(buf, sizeof buf, "%.0e", v);
  else
    std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::string chart_font() {
  for (const char* p : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/dejavu/DejaVuSans.ttf",
                        "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf"})
    if (std::filesystem::exists(p)) return p;
  return "";
}

brickfmt::Status write_line_chart(const std::string& path, const LineChart& chart) {
  const std::string font = chart_font();
  if (font.empty())
    return brickfmt::unsupported("no font to label the chart with: install fonts-dejavu-core (scripts/setup.sh does)");
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  auto fx = [&](double x) { return chart.log_x ? std::log2(x) : x; };
  for (const Series& s : chart.series)
    for (auto [x, y] : s.points) {
      if (!std::isfinite(x) || !std::isfinite(y) || (chart.log_x && !(x > 0))) continue;
      x0 = std::min(x0, fx(x));
      x1 = std::max(x1, fx(x));
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
    }
  if (!(x1 >= x0)) return brickfmt::invalid_argument(path + ": a chart without finite points");
  if (chart.y_from_zero && y0 > 0) y0 = 0;
  if (x1 == x0) x0 -= 1, x1 += 1;
  if (y1 == y0) y1 = y0 + (y0 == 0 ? 1 : std::abs(y0) * 0.1);
  const double ypad = (y1 - y0) * 0.05, xpad = (x1 - x0) * 0.04;
  y1 += ypad;
  if (!chart.y_from_zero) y0 -= ypad;
  x0 -= xpad;
  x1 += xpad;
  const int pw = kWidth - kLeft - kRight, ph = kHeight - kTop - kBottom;
  auto px = [&](double x) { return kLeft + int(std::lround((fx(x) - x0) / (x1 - x0) * pw)); };
  auto py = [&](double y) { return kTop + ph - int(std::lround((y - y0) / (y1 - y0) * ph)); };

  OIIO::ImageBuf img(OIIO::ImageSpec(kWidth, kHeight, 3, OIIO::TypeDesc::FLOAT));
  const float white[3] = {1, 1, 1};
  OIIO::ImageBufAlgo::fill(img, white);
  auto text = [&](OIIO::ImageBuf& dst, int x, int y, const std::string& t, int size, OIIO::ImageBufAlgo::TextAlignX ax,
                  OIIO::ImageBufAlgo::TextAlignY ay) {
    return OIIO::ImageBufAlgo::render_text(dst, x, y, t, size, font, kBlack, ax, ay);
  };
  using AX = OIIO::ImageBufAlgo::TextAlignX;
  using AY = OIIO::ImageBufAlgo::TextAlignY;
  // Grid and ticks.
  if (chart.log_x) {
    for (double e = std::ceil(x0); e <= x1; e += 1) {
      const double v = std::pow(2, e);
      const int x = px(v);
      OIIO::ImageBufAlgo::render_line(img, x, kTop, x, kTop + ph, kGrey);
      text(img, x, kTop + ph + 8, tick_text(v), 14, AX::Center, AY::Top);
    }
  } else {
    for (double v : nice_ticks(x0, x1, 6)) {
      const int x = kLeft + int(std::lround((v - x0) / (x1 - x0) * pw));
      OIIO::ImageBufAlgo::render_line(img, x, kTop, x, kTop + ph, kGrey);
      text(img, x, kTop + ph + 8, tick_text(v), 14, AX::Center, AY::Top);
    }
  }
  for (double v : nice_ticks(y0, y1, 6)) {
    const int y = py(v);
    OIIO::ImageBufAlgo::render_line(img, kLeft, y, kLeft + pw, y, kGrey);
    text(img, kLeft - 8, y, tick_text(v), 14, AX::Right, AY::Center);
  }
  OIIO::ImageBufAlgo::render_box(img, kLeft, kTop, kLeft + pw, kTop + ph, kBlack);
  // Labels: the title, the x label, the y label drawn sideways (rotated 90°).
  if (!text(img, kLeft + pw / 2, 30, chart.title, 20, AX::Center, AY::Center))
    return brickfmt::unsupported("OpenImageIO cannot render text with " + font);
  text(img, kLeft + pw / 2, kHeight - 24, chart.x_label, 16, AX::Center, AY::Center);
  {
    const int w = ph, h = 28;
    OIIO::ImageBuf label(OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::FLOAT));
    OIIO::ImageBufAlgo::fill(label, white);
    text(label, w / 2, h / 2, chart.y_label, 16, AX::Center, AY::Center);
    OIIO::ImageBuf turned = OIIO::ImageBufAlgo::rotate270(label);
    OIIO::ImageBufAlgo::paste(img, 14, kTop, 0, 0, turned);
  }
  // Series and legend.
  for (std::size_t i = 0; i < chart.series.size(); ++i) {
    const Series& s = chart.series[i];
    const float* c = kPalette[i % (sizeof kPalette / sizeof kPalette[0])];
    bool have_prev = false;
    int ox = 0, oy = 0;
    for (std::size_t j = 0; j < s.points.size(); ++j) {
      const auto [x, y] = s.points[j];
      if (!std::isfinite(x) || !std::isfinite(y) || (chart.log_x && !(x > 0))) {
        have_prev = false;
        continue;
      }
      const int X = px(x), Y = py(y);
      if (have_prev) {
        OIIO::ImageBufAlgo::render_line(img, ox, oy, X, Y, {c, 3});
        OIIO::ImageBufAlgo::render_line(img, ox, oy + 1, X, Y + 1, {c, 3});
      }
      OIIO::ImageBufAlgo::render_box(img, X - 3, Y - 3, X + 3, Y + 3, {c, 3}, true);
      if (j < s.labels.size() && !s.labels[j].empty()) text(img, X + 6, Y - 6, s.labels[j], 12, AX::Left, AY::Baseline);
      ox = X;
      oy = Y;
      have_prev = true;
    }
    const int ly = kTop + 12 + int(i) * 24;
    OIIO::ImageBufAlgo::render_box(img, kLeft + pw + 14, ly - 6, kLeft + pw + 34, ly + 6, {c, 3}, true);
    text(img, kLeft + pw + 42, ly, s.name, 14, AX::Left, AY::Center);
  }
  const std::string tmp = path + ".tmp.png";
  OIIO::ImageBuf out(OIIO::ImageSpec(kWidth, kHeight, 3, OIIO::TypeDesc::UINT8));
  OIIO::ImageBufAlgo::copy(out, img, OIIO::TypeDesc::UINT8);
  if (!out.write(tmp, OIIO::TypeDesc::UINT8, "png")) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    return brickfmt::io_error(path + ": cannot write the chart: " + out.geterror());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return brickfmt::io_error(path + ": " + ec.message());
  return brickfmt::Status::ok();
}

}  // namespace brickbench
