#include "transfer_function.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace brickview {
using brickfmt::invalid_argument;
using brickfmt::Result;

const char* tf_preset_names() { return "grey, mri, ct-bone, ct-soft, fire"; }
std::vector<std::string> tf_preset_list() { return {"grey", "mri", "ct-bone", "ct-soft", "fire"}; }

std::string tf_spec_json(const TfSpec& spec) {
  nlohmann::json points = nlohmann::json::array();
  for (const TfPoint& q : spec.points)  // floats widen to double exactly; dump() round-trips doubles
    points.push_back({q.x, double(q.rgba[0]), double(q.rgba[1]), double(q.rgba[2]), double(q.rgba[3])});
  return nlohmann::json{{"domain", spec.domain == TfDomain::kNormalized ? "normalized" : "physical"},
                        {"points", points}}
      .dump();
}

Result<TfSpec> tf_preset(const std::string& name) {
  auto p = [](double x, float r, float g, float b, float a) { return TfPoint{x, {r, g, b, a}}; };
  if (name == "grey")
    return TfSpec{TfDomain::kNormalized, {p(0, 0, 0, 0, 0), p(0.05, 0, 0, 0, 0), p(1, 1, 1, 1, 0.12f)}};
  if (name == "mri")
    return TfSpec{TfDomain::kNormalized,
                  {p(0, 0, 0, 0, 0), p(0.12, 0.6f, 0.4f, 0.3f, 0), p(0.3, 0.9f, 0.7f, 0.6f, 0.02f),
                   p(0.6, 1, 0.9f, 0.8f, 0.1f), p(1, 1, 1, 1, 0.3f)}};
  if (name == "fire")
    return TfSpec{TfDomain::kNormalized,
                  {p(0, 0, 0, 0, 0), p(0.1, 0.3f, 0, 0, 0), p(0.4, 0.9f, 0.2f, 0, 0.05f), p(0.7, 1, 0.7f, 0.1f, 0.3f),
                   p(1, 1, 1, 0.8f, 0.8f)}};
  if (name == "ct-bone")  // Hounsfield units
    return TfSpec{TfDomain::kPhysical,
                  {p(-3000, 0, 0, 0, 0), p(150, 0.9f, 0.75f, 0.6f, 0), p(300, 1, 0.9f, 0.8f, 0.2f),
                   p(1000, 1, 1, 0.95f, 0.7f), p(4000, 1, 1, 1, 0.9f)}};
  if (name == "ct-soft")
    return TfSpec{TfDomain::kPhysical,
                  {p(-3000, 0, 0, 0, 0), p(-300, 0.6f, 0.3f, 0.2f, 0), p(-50, 0.8f, 0.45f, 0.35f, 0.01f),
                   p(60, 0.9f, 0.55f, 0.45f, 0.04f), p(200, 1, 0.85f, 0.75f, 0.2f), p(1000, 1, 1, 0.95f, 0.6f),
                   p(4000, 1, 1, 1, 0.7f)}};
  return invalid_argument("unknown transfer function preset '" + name + "' (presets: " + tf_preset_names() + ")");
}

namespace {
Result<TfSpec> finish(TfSpec spec, const std::string& where) {
  if (spec.points.empty()) return invalid_argument(where + ": no control points");
  for (const TfPoint& q : spec.points) {
    if (!std::isfinite(q.x)) return invalid_argument(where + ": a control point's position is not finite");
    for (float c : q.rgba)
      if (!(c >= 0 && c <= 1)) return invalid_argument(where + ": colours and opacities must lie in 0..1");
  }
  std::stable_sort(spec.points.begin(), spec.points.end(),
                   [](const TfPoint& a, const TfPoint& b) { return a.x < b.x; });
  return spec;
}
Result<TfDomain> parse_domain(const std::string& s, const std::string& where) {
  if (s == "normalized" || s == "normalised") return TfDomain::kNormalized;
  if (s == "physical" || s == "value") return TfDomain::kPhysical;
  return invalid_argument(where + ": domain must be 'normalized' or 'physical', not '" + s + "'");
}
}  // namespace

Result<TfSpec> parse_tf_text(const std::string& text, const std::string& where) {
  TfSpec spec;
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '{') {
    try {
      const auto j = nlohmann::json::parse(text);
      if (j.contains("domain")) {
        BRICKFMT_ASSIGN_OR_RETURN(spec.domain, parse_domain(j.at("domain").get<std::string>(), where));
      }
      for (const auto& q : j.at("points")) {
        if (q.size() != 5) return invalid_argument(where + ": each point is [x, r, g, b, a]");
        spec.points.push_back(
            {q[0].get<double>(), {q[1].get<float>(), q[2].get<float>(), q[3].get<float>(), q[4].get<float>()}});
      }
    } catch (const nlohmann::json::exception& e) {
      return invalid_argument(where + ": " + e.what());
    }
    return finish(std::move(spec), where);
  }
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (auto h = line.find('#'); h != std::string::npos) line.resize(h);
    std::istringstream ls(line);
    std::string word;
    if (!(ls >> word)) continue;
    if (word == "domain") {
      std::string d;
      ls >> d;
      BRICKFMT_ASSIGN_OR_RETURN(spec.domain, parse_domain(d, where + ":" + std::to_string(n)));
      continue;
    }
    TfPoint q;
    std::istringstream all(line);
    if (!(all >> q.x >> q.rgba[0] >> q.rgba[1] >> q.rgba[2] >> q.rgba[3]))
      return invalid_argument(where + ":" + std::to_string(n) + ": expected 'x r g b a'");
    spec.points.push_back(q);
  }
  return finish(std::move(spec), where);
}

Result<TfSpec> load_tf_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return brickfmt::io_error(path + ": cannot open the transfer function file");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_tf_text(ss.str(), path);
}

Result<TransferFunction> TransferFunction::create(const TfSpec& spec, double lo, double hi, double slope,
                                                  double intercept) {
  if (spec.points.empty()) return invalid_argument("transfer function without control points");
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi >= lo))
    return invalid_argument("the value range for the transfer function is not finite (use --range LO,HI)");
  if (!(slope != 0) || !std::isfinite(slope) || !std::isfinite(intercept))
    return invalid_argument("the rescale slope/intercept are not usable");
  TransferFunction tf;
  tf.lo_ = lo;
  tf.hi_ = hi > lo ? hi : lo + 1;
  tf.scale_ = (kEntries - 1) / (tf.hi_ - tf.lo_);
  if (!std::isfinite(tf.scale_)) tf.scale_ = 0;  // lo + 1 == lo (|lo| ≥ 2^53): one colour for all
  tf.table_.resize(kEntries);
  const auto& pts = spec.points;
  for (int i = 0; i < kEntries; ++i) {
    const double stored = tf.lo_ + (tf.hi_ - tf.lo_) * i / (kEntries - 1);
    const double x =
        spec.domain == TfDomain::kNormalized ? (stored - tf.lo_) / (tf.hi_ - tf.lo_) : stored * slope + intercept;
    std::array<float, 4> c{};
    if (x <= pts.front().x) {
      c = pts.front().rgba;
    } else if (x >= pts.back().x) {
      c = pts.back().rgba;
    } else {
      const auto it = std::upper_bound(pts.begin(), pts.end(), x, [](double v, const TfPoint& q) { return v < q.x; });
      const TfPoint& b = *it;
      const TfPoint& a = *(it - 1);
      const double w = b.x > a.x ? (x - a.x) / (b.x - a.x) : 1;
      for (int ch = 0; ch < 4; ++ch) c[ch] = static_cast<float>(a.rgba[ch] + (b.rgba[ch] - a.rgba[ch]) * w);
    }
    tf.table_[i] = c;
  }
  // Sparse table for O(1) range maxima of opacity.
  const int levels = std::bit_width(static_cast<unsigned>(kEntries));
  tf.sparse_.assign(levels, std::vector<float>(kEntries));
  for (int i = 0; i < kEntries; ++i) tf.sparse_[0][i] = tf.table_[i][3];
  for (int j = 1; j < levels; ++j)
    for (int i = 0; i + (1 << j) <= kEntries; ++i)
      tf.sparse_[j][i] = std::max(tf.sparse_[j - 1][i], tf.sparse_[j - 1][i + (1 << (j - 1))]);
  return tf;
}

float TransferFunction::max_alpha(double lo, double hi) const {
  if (!(lo <= hi)) return 0;  // NaN range: a brick of only NaNs shows nothing
  auto index = [&](double v, bool up) {
    // Values are rounded to float before lookup(); rounding is monotone, so
    // the rounded bounds bound every rounded sample. Same arithmetic as lookup().
    const double f = position(static_cast<double>(static_cast<float>(v)));
    const double e = up ? std::ceil(f) : std::floor(f);
    return static_cast<int>(e);
  };
  const int a = index(lo, false), b = index(hi, true);
  const int j = std::bit_width(static_cast<unsigned>(b - a + 1)) - 1;
  return std::max(sparse_[j][a], sparse_[j][b - (1 << j) + 1]);
}

}  // namespace brickview
