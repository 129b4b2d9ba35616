// Option values as text, parsed one way for every caller: the command-line tools, the
// streaming writer's options (brickfmt/stream.h) and the capture interposer's
// BRICK_CAPTURE all accept exactly the same spellings.
//   auto bytes = brickfmt::parse_byte_size("512MiB");   // 536870912
//   auto brick = brickfmt::parse_vec3u_text("64", true); // {64, 64, 64}
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "brickfmt/export.hpp"
#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"

namespace brickfmt {

// "512MiB", "2GiB", "1.5G", "4096", "64k" (k/M/G/T, with or without "iB"/"B", binary
// multiples). nullopt on anything else, or above 9.2e18 bytes.
BRICKFMT_API std::optional<std::uint64_t> parse_byte_size(std::string_view text);

// "64,64,32" or "64x64x32"; with allow_scalar also "64" → 64,64,64. Decimal digits only
// (at most 18 per value). nullopt on anything else.
BRICKFMT_API std::optional<Vec3u> parse_vec3u_text(std::string_view text, bool allow_scalar);
// The same for finite doubles ("0.7,0.7,1.25").
BRICKFMT_API std::optional<Vec3d> parse_vec3d_text(std::string_view text, bool allow_scalar);

// "key=value;key=value" (empty items skipped; a value may hold '=' and ','), in order.
// Errors: kInvalidArgument naming an item that is not key=value (`what` prefixes it).
BRICKFMT_API Result<std::vector<std::pair<std::string, std::string>>> parse_key_value_list(std::string_view text,
                                                                                           std::string_view what);

// A decimal integer in [0, max], digits only (no sign, no spaces). nullopt otherwise.
BRICKFMT_API std::optional<std::uint64_t> parse_decimal(std::string_view text, std::uint64_t max);

}  // namespace brickfmt
