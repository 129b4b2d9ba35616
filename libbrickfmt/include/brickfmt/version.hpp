// The library's own version (the format's is in format.hpp).
#pragma once

namespace brickfmt {
// "0.1.0"
const char* library_version();
}  // namespace brickfmt
