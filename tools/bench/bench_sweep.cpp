#include "bench_sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>

namespace brickbench {
namespace {

template <class T>
T pick(const std::vector<T>& list, const T& preferred) {
  return std::find(list.begin(), list.end(), preferred) != list.end() ? preferred : list.front();
}

bool same_codec(const brickfmt::CodecSpec& a, const brickfmt::CodecSpec& b) {
  return a.id == b.id && a.level == b.level;
}

}  // namespace

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(',', start), text.size());
    if (end > start) out.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

brickfmt::Result<SweepLists> parse_sweep(const std::string& bricks, const std::string& codecs,
                                         const std::string& ghosts, const std::string& layouts) {
  SweepLists l;
  for (const std::string& b : split_list(bricks)) {
    char* end = nullptr;
    const unsigned long v = std::strtoul(b.c_str(), &end, 10);
    if (*end != '\0' || v < 1 || v > 4096)
      return brickfmt::invalid_argument("--brick: '" + b + "' is not a size 1..4096");
    l.bricks.push_back(static_cast<std::uint32_t>(v));
  }
  for (const std::string& c : split_list(codecs)) {
    auto spec = brickfmt::parse_codec_spec(c);
    if (!spec) return brickfmt::invalid_argument("--codec: " + spec.status().message());
    if (brickfmt::codec_is_lossy(spec->id))
      return brickfmt::invalid_argument("--codec: '" + c + "' is lossy: give it to --lossy");
    l.codecs.push_back(*spec);
  }
  for (const std::string& g : split_list(ghosts)) {
    char* end = nullptr;
    const unsigned long v = std::strtoul(g.c_str(), &end, 10);
    if (*end != '\0' || g.empty() || v > 4) return brickfmt::invalid_argument("--ghost: '" + g + "' is not 0..4");
    l.ghosts.push_back(static_cast<std::uint32_t>(v));
  }
  for (const std::string& name : split_list(layouts)) {
    auto layout = brickfmt::parse_layout(name);
    if (!layout)
      return brickfmt::invalid_argument("--layout: '" + name + "' is not scanline, morton, hilbert or random");
    l.layouts.push_back(*layout);
  }
  if (l.bricks.empty() || l.codecs.empty() || l.ghosts.empty() || l.layouts.empty())
    return brickfmt::invalid_argument("--brick, --codec, --ghost and --layout each need at least one value");
  std::sort(l.bricks.begin(), l.bricks.end());
  l.bricks.erase(std::unique(l.bricks.begin(), l.bricks.end()), l.bricks.end());
  return l;
}

std::string setting_name(const brickfmt::BuildOptions& o) {
  std::string n = "b" + std::to_string(o.brick_inner[0]) + " g" + std::to_string(o.ghost) + " " +
                  brickfmt::to_string(o.chain.codec);
  if (o.chain.quantize_bits()) n += " q" + std::to_string(o.chain.quantize_bits());
  return n + " " + brickfmt::layout_name(o.layout);
}

Setting make_setting(const brickfmt::BuildOptions& common, std::uint32_t brick, const brickfmt::CodecSpec& codec,
                     std::uint32_t ghost, brickfmt::Layout layout) {
  Setting s;
  s.options = common;
  s.options.brick_inner = {brick, brick, brick};
  s.options.ghost = ghost;
  s.options.chain.codec = codec;
  s.options.layout = layout;
  s.name = setting_name(s.options);
  return s;
}

Setting base_setting(const SweepLists& l, const brickfmt::BuildOptions& common) {
  brickfmt::CodecSpec codec = l.codecs.front();
  for (const auto& c : l.codecs)
    if (c.id == brickfmt::CodecId::kLz4) codec = c;
  return make_setting(common, pick<std::uint32_t>(l.bricks, 64), codec, pick<std::uint32_t>(l.ghosts, 1),
                      l.layouts.front());
}

std::vector<Setting> sweep_settings(const SweepLists& l, const brickfmt::BuildOptions& common) {
  const Setting base = base_setting(l, common);
  std::vector<Setting> out{base};
  std::set<std::string> seen{base.name};
  auto add = [&](std::uint32_t b, const brickfmt::CodecSpec& c, std::uint32_t g, brickfmt::Layout lay) {
    Setting s = make_setting(common, b, c, g, lay);
    if (seen.insert(s.name).second) out.push_back(s);
  };
  const brickfmt::BuildOptions& o = base.options;
  const std::uint32_t b0 = static_cast<std::uint32_t>(o.brick_inner[0]);
  if (l.full_grid) {
    for (auto lay : l.layouts)
      for (auto g : l.ghosts)
        for (const auto& c : l.codecs)
          for (auto b : l.bricks) add(b, c, g, lay);
    return out;
  }
  for (auto b : l.bricks) add(b, o.chain.codec, o.ghost, o.layout);
  for (const auto& c : l.codecs)
    if (!same_codec(c, o.chain.codec)) add(b0, c, o.ghost, o.layout);
  for (auto g : l.ghosts) add(b0, o.chain.codec, g, o.layout);
  for (auto lay : l.layouts) add(b0, o.chain.codec, o.ghost, lay);
  return out;
}

namespace {

// The lossy variants of a setting: zfp at an absolute accuracy, or quantisation then its lossless codec.
Setting with_zfp(Setting s, double accuracy, const std::string& relative) {
  s.lossy = true;
  s.options.chain =
      brickfmt::make_codec_chain(brickfmt::CodecSpec{brickfmt::CodecId::kZfp, 0, accuracy}, s.options.chain.shuffle());
  char acc[32];
  std::snprintf(acc, sizeof acc, "%.3g", accuracy);
  s.name = "b" + std::to_string(s.options.brick_inner[0]) + " g" + std::to_string(s.options.ghost) +
           " zfp:accuracy=" + acc + " (" + relative + " of range) " + brickfmt::layout_name(s.options.layout);
  return s;
}

Setting with_quantization(Setting s, std::uint32_t bits) {
  s.lossy = true;
  s.options.chain = brickfmt::make_codec_chain(s.options.chain.codec, s.options.chain.shuffle(), bits);
  s.name = setting_name(s.options);
  return s;
}

}  // namespace

brickfmt::Result<std::vector<Setting>> lossy_settings(const std::string& list, const Setting& base, double range) {
  std::vector<Setting> out;
  for (const std::string& item : split_list(list)) {
    if (item.rfind("zfp:", 0) == 0) {
      char* end = nullptr;
      const double rel = std::strtod(item.c_str() + 4, &end);
      if (*end != '\0' || !(rel > 0) || !std::isfinite(rel))
        return brickfmt::invalid_argument("--lossy: '" + item + "': zfp:R needs R > 0 (accuracy R × the data range)");
      out.push_back(with_zfp(base, rel * (range > 0 ? range : 1), item.substr(4)));
    } else if (item == "quantize:8" || item == "quantize:16") {
      out.push_back(with_quantization(base, item == "quantize:8" ? 8 : 16));
    } else {
      return brickfmt::invalid_argument("--lossy: '" + item + "' is not zfp:R, quantize:8 or quantize:16");
    }
  }
  return out;
}

}  // namespace brickbench
