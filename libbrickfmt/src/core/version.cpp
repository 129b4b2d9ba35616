#include "brickfmt/version.hpp"

namespace brickfmt {
const char* library_version() { return BRICKFMT_VERSION_STRING; }
}  // namespace brickfmt
