#include "stream/step_pattern.hpp"

#include <filesystem>

namespace brickfmt::detail {

Result<StepPattern> StepPattern::parse(const std::string& pattern) {
  StepPattern p;
  p.text_ = pattern;
  if (pattern.empty()) return invalid_argument("the step file pattern is empty");
  std::string* out = &p.prefix_;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') {
      *out += pattern[i];
      continue;
    }
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      *out += '%';
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    bool zero = false;
    if (j < pattern.size() && pattern[j] == '0') zero = true, ++j;
    int width = 0;
    while (j < pattern.size() && pattern[j] >= '0' && pattern[j] <= '9' && width <= 20) {
      width = width * 10 + (pattern[j] - '0');
      ++j;
    }
    if (j >= pattern.size() || (pattern[j] != 'd' && pattern[j] != 'i' && pattern[j] != 'u') || width > 20) {
      return invalid_argument("step file pattern '" + pattern +
                              "': after % only an integer conversion such as %d or %04d (or %% for a %)");
    }
    if (p.has_conversion_) {
      return invalid_argument("step file pattern '" + pattern + "' has more than one %d: the step index is one number");
    }
    p.has_conversion_ = true;
    p.zero_pad_ = zero;
    p.width_ = width;
    out = &p.suffix_;
    i = j;
  }
  return p;
}

std::string StepPattern::format(std::int64_t step) const {
  if (!has_conversion_) return prefix_;
  // The magnitude in unsigned arithmetic, so INT64_MIN has one too.
  const std::uint64_t magnitude = step < 0 ? std::uint64_t(0) - static_cast<std::uint64_t>(step) : std::uint64_t(step);
  const std::string digits = std::to_string(magnitude);
  const std::string sign = step < 0 ? "-" : "";
  std::string number = sign + digits;
  if (static_cast<int>(number.size()) < width_) {
    const std::size_t pad = static_cast<std::size_t>(width_) - number.size();
    number = zero_pad_ ? sign + std::string(pad, '0') + digits : std::string(pad, ' ') + number;
  }
  return prefix_ + number + suffix_;
}

std::string StepPattern::default_manifest() const {
  const std::filesystem::path base(prefix_);
  std::string stem = has_conversion_ ? base.filename().string() : base.stem().string();
  while (!stem.empty() && (stem.back() == '_' || stem.back() == '-' || stem.back() == '.' || stem.back() == ' ')) {
    stem.pop_back();
  }
  return (base.parent_path() / (stem.empty() ? std::string("series.json") : stem + ".series.json")).string();
}

}  // namespace brickfmt::detail
