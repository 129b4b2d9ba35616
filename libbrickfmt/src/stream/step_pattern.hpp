// A step file name pattern: "out_%04d.brick" → "out_0012.brick" for step 12. Parsed once
// (never handed to printf): one integer conversion (%d, %i or %u with an optional 0 flag and
// a width up to 20) and %% for a literal %; nothing else after a %.
#pragma once

#include <cstdint>
#include <string>

#include "brickfmt/status.hpp"

namespace brickfmt::detail {

class StepPattern {
 public:
  // Errors: kInvalidArgument (empty, an unknown conversion, more than one).
  static Result<StepPattern> parse(const std::string& pattern);
  bool has_conversion() const { return has_conversion_; }
  std::string format(std::int64_t step) const;
  // The default manifest beside the files: the file name's text before the conversion
  // (without one: the name's stem), trailing '_', '-', '.' and ' ' dropped, +
  // ".series.json" ("series.json" if nothing is left).
  std::string default_manifest() const;
  const std::string& text() const { return text_; }

 private:
  std::string text_, prefix_, suffix_;  // prefix/suffix with %% already undone
  bool has_conversion_ = false;
  bool zero_pad_ = false;
  int width_ = 0;
};

}  // namespace brickfmt::detail
