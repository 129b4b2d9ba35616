// The library's own version (the format's is in format.hpp).
#pragma once

#include "brickfmt/export.hpp"

namespace brickfmt {
// "0.1.0"
BRICKFMT_API const char* library_version();
}  // namespace brickfmt
