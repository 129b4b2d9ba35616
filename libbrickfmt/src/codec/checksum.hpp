// The payload checksum named in spec/FORMAT.md: XXH3-64, seed 0 (library-internal).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace brickfmt::detail {

// XXH3_64bits(data, size) with seed 0; the empty input has a defined value too.
std::uint64_t checksum64(std::span<const std::byte> data);

}  // namespace brickfmt::detail
