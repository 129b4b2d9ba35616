// Piecewise-linear RGBA transfer functions over stored voxel values, from
// built-in presets or a small text/JSON file, tabulated for sampling, with
// the range query empty-space skipping asks: can anything in [lo, hi] be seen?
//
// Opacity is per level-0 voxel: a sample taken `s` voxels apart gets
// 1 − (1 − α)^s (opacity correction), so images do not depend on the sampling rate.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "brickfmt/status.hpp"

namespace brickview {

struct TfPoint {
  double x = 0;  // in the function's domain (see TfDomain)
  std::array<float, 4> rgba{};
};

// Where control points live. kNormalized: 0..1 over the data's value range.
// kPhysical: physical values (the file's rescale applied, e.g. HU).
enum class TfDomain { kNormalized, kPhysical };

struct TfSpec {
  TfDomain domain = TfDomain::kNormalized;
  std::vector<TfPoint> points;  // sorted by x
};

// Names: grey, mri, ct-bone, ct-soft, fire.
brickfmt::Result<TfSpec> tf_preset(const std::string& name);
const char* tf_preset_names();
std::vector<std::string> tf_preset_list();  // the names above, in that order
// {"domain": "normalized"|"physical", "points": [[x, r, g, b, a], ...]}: the form
// parse_tf_text reads, each number exactly (what `brick-view --print-tf` writes for the web viewer).
std::string tf_spec_json(const TfSpec& spec);
// Text: one "x r g b a" per line (# comments), optionally a first line
// "domain normalized|physical". JSON: {"domain": "...", "points": [[x,r,g,b,a], ...]}.
brickfmt::Result<TfSpec> load_tf_file(const std::string& path);
brickfmt::Result<TfSpec> parse_tf_text(const std::string& text, const std::string& where);

class TransferFunction {
 public:
  static constexpr int kEntries = 4096;
  // `lo`, `hi`: the data's stored value range; physical = stored × slope + intercept.
  static brickfmt::Result<TransferFunction> create(const TfSpec& spec, double lo, double hi, double slope,
                                                   double intercept);
  // RGBA at stored value v (linear between table entries; clamped at the ends;
  // NaN is transparent).
  std::array<float, 4> lookup(float v) const {
    if (!(v == v)) return {0, 0, 0, 0};
    const double f = position(v);
    const int i = static_cast<int>(f);
    const int j = i + 1 < kEntries ? i + 1 : i;
    const float w = static_cast<float>(f - i);
    const auto& a = table_[i];
    const auto& b = table_[j];
    return {a[0] + (b[0] - a[0]) * w, a[1] + (b[1] - a[1]) * w, a[2] + (b[2] - a[2]) * w, a[3] + (b[3] - a[3]) * w};
  }
  // The table position of value v, in [0, kEntries − 1] (double: subnormal and
  // huge ranges alike; ±Inf clamp to the ends).
  double position(double v) const {
    const double f = (v - lo_) * scale_;
    return f > 0 ? (f < kEntries - 1 ? f : kEntries - 1) : 0;  // NaN (Inf × 0) → 0
  }
  // The largest opacity any value in [lo, hi] can get (0: such a brick is empty). O(1).
  float max_alpha(double lo, double hi) const;
  double domain_lo() const { return lo_; }
  double domain_hi() const { return hi_; }

 private:
  double lo_ = 0, hi_ = 1;
  double scale_ = 1;  // entries per unit value; 0 for a degenerate range (every value → entry 0)
  std::vector<std::array<float, 4>> table_;
  std::vector<std::vector<float>> sparse_;  // sparse_[j][i] = max alpha of entries i .. i + 2^j − 1
};

}  // namespace brickview
