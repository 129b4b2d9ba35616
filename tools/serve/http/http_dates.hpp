// HTTP dates (RFC 9110 §5.6.7): written as IMF-fixdate, read in that form
// only (the obsolete RFC 850 and asctime forms make a conditional header be
// ignored, which is always safe: the full response is sent).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace brickserve {

// "Sun, 06 Nov 1994 08:49:37 GMT" for Unix time `seconds`.
std::string format_http_date(std::int64_t seconds);
// The Unix time of an IMF-fixdate, or nullopt.
std::optional<std::int64_t> parse_http_date(std::string_view text);

}  // namespace brickserve
