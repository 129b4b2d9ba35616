// PNG line charts for the trade curves, drawn with OpenImageIO (lines, boxes
// and DejaVu Sans text from Debian's fonts-dejavu-core): title, labelled axes
// with units, ticks, one coloured polyline per series, a legend.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "brickfmt/status.hpp"

namespace brickbench {

struct Series {
  std::string name;
  std::vector<std::pair<double, double>> points;  // (x, y), drawn in this order
  std::vector<std::string> labels;                // optional text beside each point
};

struct LineChart {
  std::string title, x_label, y_label;  // labels carry their units, e.g. "stored size (MiB)"
  bool log_x = false;                   // log2 axis (brick sizes)
  bool y_from_zero = true;
  std::vector<Series> series;
};

// The font render_text is given (a full path), or "" when none is installed.
std::string chart_font();

// Writes an 8-bit RGB PNG (temporary name, then rename). Errors: kInvalidArgument
// (no points), kUnsupported (no font to draw text with), kIo.
brickfmt::Status write_line_chart(const std::string& path, const LineChart& chart);

}  // namespace brickbench
