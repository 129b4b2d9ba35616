#include "codec/checksum.hpp"

// Header-only xxHash, in this one translation unit: no link dependency on libxxhash,
// and XXH3 inlines into checksum64 (it runs over every brick).
#define XXH_INLINE_ALL
#include <xxhash.h>

namespace brickfmt::detail {

std::uint64_t checksum64(std::span<const std::byte> data) { return XXH3_64bits(data.data(), data.size()); }

}  // namespace brickfmt::detail
