// Number formatting shared by brick-bench's tables, CSV and charts.
#pragma once

#include <cstdio>
#include <string>

namespace brickbench {

inline constexpr double kMiB = 1024.0 * 1024.0;

// One number through a printf format ("%.2f").
inline std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

}  // namespace brickbench
