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

// The plot area: the value ranges shown (x as plotted: log2 on a log axis) and
// their mapping to pixels.
struct PlotArea {
  bool log_x = false;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  int pw = kWidth - kLeft - kRight, ph = kHeight - kTop - kBottom;
  double fx(double x) const { return log_x ? std::log2(x) : x; }
  int px(double x) const { return kLeft + int(std::lround((fx(x) - x0) / (x1 - x0) * pw)); }
  int py(double y) const { return kTop + ph - int(std::lround((y - y0) / (y1 - y0) * ph)); }
  bool drawable(double x, double y) const { return std::isfinite(x) && std::isfinite(y) && (!log_x || x > 0); }
};

// The ranges of every drawable point, padded. Errors: kInvalidArgument (no drawable point).
brickfmt::Result<PlotArea> plot_area(const std::string& path, const LineChart& chart) {
  PlotArea a;
  a.log_x = chart.log_x;
  a.x0 = a.y0 = std::numeric_limits<double>::infinity();
  a.x1 = a.y1 = -a.x0;
  for (const Series& s : chart.series)
    for (auto [x, y] : s.points) {
      if (!a.drawable(x, y)) continue;
      a.x0 = std::min(a.x0, a.fx(x));
      a.x1 = std::max(a.x1, a.fx(x));
      a.y0 = std::min(a.y0, y);
      a.y1 = std::max(a.y1, y);
    }
  if (!(a.x1 >= a.x0)) return brickfmt::invalid_argument(path + ": a chart without finite points");
  if (chart.y_from_zero && a.y0 > 0) a.y0 = 0;
  if (a.x1 == a.x0) a.x0 -= 1, a.x1 += 1;
  if (a.y1 == a.y0) a.y1 = a.y0 + (a.y0 == 0 ? 1 : std::abs(a.y0) * 0.1);
  const double ypad = (a.y1 - a.y0) * 0.05, xpad = (a.x1 - a.x0) * 0.04;
  a.y1 += ypad;
  if (!chart.y_from_zero) a.y0 -= ypad;
  a.x0 -= xpad;
  a.x1 += xpad;
  return a;
}

using AX = OIIO::ImageBufAlgo::TextAlignX;
using AY = OIIO::ImageBufAlgo::TextAlignY;
const float kWhite[3] = {1, 1, 1};

// An RGB float image with the chart's font.
struct Canvas {
  OIIO::ImageBuf img;
  std::string font;
  bool text(OIIO::ImageBuf& dst, int x, int y, const std::string& t, int size, AX ax, AY ay) const {
    return OIIO::ImageBufAlgo::render_text(dst, x, y, t, size, font, kBlack, ax, ay);
  }
  bool text(int x, int y, const std::string& t, int size, AX ax, AY ay) { return text(img, x, y, t, size, ax, ay); }
};

// Grid lines with their tick labels (powers of two on a log axis), and the frame.
void draw_grid(Canvas& c, const PlotArea& a) {
  std::vector<double> xticks;
  if (a.log_x) {
    for (double e = std::ceil(a.x0); e <= a.x1; e += 1) xticks.push_back(std::pow(2, e));
  } else {
    xticks = nice_ticks(a.x0, a.x1, 6);
  }
  for (double v : xticks) {
    const int x = a.px(v);
    OIIO::ImageBufAlgo::render_line(c.img, x, kTop, x, kTop + a.ph, kGrey);
    c.text(x, kTop + a.ph + 8, tick_text(v), 14, AX::Center, AY::Top);
  }
  for (double v : nice_ticks(a.y0, a.y1, 6)) {
    const int y = a.py(v);
    OIIO::ImageBufAlgo::render_line(c.img, kLeft, y, kLeft + a.pw, y, kGrey);
    c.text(kLeft - 8, y, tick_text(v), 14, AX::Right, AY::Center);
  }
  OIIO::ImageBufAlgo::render_box(c.img, kLeft, kTop, kLeft + a.pw, kTop + a.ph, kBlack);
}

// The title, the x label, the y label drawn sideways (rotated 90°). Errors: kUnsupported (no text).
brickfmt::Status draw_labels(Canvas& c, const LineChart& chart, const PlotArea& a) {
  if (!c.text(kLeft + a.pw / 2, 30, chart.title, 20, AX::Center, AY::Center))
    return brickfmt::unsupported("OpenImageIO cannot render text with " + c.font);
  c.text(kLeft + a.pw / 2, kHeight - 24, chart.x_label, 16, AX::Center, AY::Center);
  const int w = a.ph, h = 28;
  OIIO::ImageBuf label(OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::FLOAT));
  OIIO::ImageBufAlgo::fill(label, kWhite);
  c.text(label, w / 2, h / 2, chart.y_label, 16, AX::Center, AY::Center);
  OIIO::ImageBuf turned = OIIO::ImageBufAlgo::rotate270(label);
  OIIO::ImageBufAlgo::paste(c.img, 14, kTop, 0, 0, turned);
  return brickfmt::Status::ok();
}

// One polyline with its point marks and labels (broken at undrawable points), and its legend entry.
void draw_series(Canvas& c, const Series& s, std::size_t i, const PlotArea& a) {
  const float* col = kPalette[i % (sizeof kPalette / sizeof kPalette[0])];
  bool have_prev = false;
  int ox = 0, oy = 0;
  for (std::size_t j = 0; j < s.points.size(); ++j) {
    const auto [x, y] = s.points[j];
    if (!a.drawable(x, y)) {
      have_prev = false;
      continue;
    }
    const int X = a.px(x), Y = a.py(y);
    if (have_prev) {
      OIIO::ImageBufAlgo::render_line(c.img, ox, oy, X, Y, {col, 3});
      OIIO::ImageBufAlgo::render_line(c.img, ox, oy + 1, X, Y + 1, {col, 3});
    }
    OIIO::ImageBufAlgo::render_box(c.img, X - 3, Y - 3, X + 3, Y + 3, {col, 3}, true);
    if (j < s.labels.size() && !s.labels[j].empty()) c.text(X + 6, Y - 6, s.labels[j], 12, AX::Left, AY::Baseline);
    ox = X;
    oy = Y;
    have_prev = true;
  }
  const int ly = kTop + 12 + int(i) * 24;
  OIIO::ImageBufAlgo::render_box(c.img, kLeft + a.pw + 14, ly - 6, kLeft + a.pw + 34, ly + 6, {col, 3}, true);
  c.text(kLeft + a.pw + 42, ly, s.name, 14, AX::Left, AY::Center);
}

// 8-bit PNG under a temporary name, then renamed into place.
brickfmt::Status write_png_atomically(const OIIO::ImageBuf& img, const std::string& path) {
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

}  // namespace

std::string chart_font() {
  for (const char* p : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/dejavu/DejaVuSans.ttf",
                        "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf"})
    if (std::filesystem::exists(p)) return p;
  return "";
}

brickfmt::Status write_line_chart(const std::string& path, const LineChart& chart) {
  Canvas c{OIIO::ImageBuf(OIIO::ImageSpec(kWidth, kHeight, 3, OIIO::TypeDesc::FLOAT)), chart_font()};
  if (c.font.empty())
    return brickfmt::unsupported("no font to label the chart with: install fonts-dejavu-core (scripts/setup.sh does)");
  BRICKFMT_ASSIGN_OR_RETURN(const PlotArea area, plot_area(path, chart));
  OIIO::ImageBufAlgo::fill(c.img, kWhite);
  draw_grid(c, area);
  BRICKFMT_RETURN_IF_ERROR(draw_labels(c, chart, area));
  for (std::size_t i = 0; i < chart.series.size(); ++i) draw_series(c, chart.series[i], i, area);
  return write_png_atomically(c.img, path);
}

}  // namespace brickbench
