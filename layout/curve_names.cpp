// Layout <-> name, used by the CLI (--layout) and by tools that print file summaries.
#include "brickfmt/layout.hpp"

namespace brickfmt {

const char* layout_name(Layout layout) {
  switch (layout) {
    case Layout::kScanline:
      return "scanline";
    case Layout::kMorton:
      return "morton";
    case Layout::kHilbert:
      return "hilbert";
    case Layout::kRandom:
      return "random";
  }
  return "unknown";  // a value read from a file that no enumerator names
}

std::optional<Layout> parse_layout(std::string_view name) {
  for (Layout layout : {Layout::kScanline, Layout::kMorton, Layout::kHilbert, Layout::kRandom}) {
    if (name == layout_name(layout)) return layout;
  }
  return std::nullopt;
}

}  // namespace brickfmt
