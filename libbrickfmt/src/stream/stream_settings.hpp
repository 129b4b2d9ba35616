// The streaming writer's options as brick-convert spells them, and the one translation
// from them to the builder's BuildOptions and to the provenance brick-convert records,
// so a stream's step files are byte for byte what brick-convert makes of a raw dump.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "brickfmt/builder.hpp"
#include "brickfmt/status.hpp"

namespace brickfmt::detail {

struct StreamSettings {
  // brick-convert's option texts and defaults; kept as text because brick-convert records
  // them as typed ("brick=64" and "brick=64,64,64" are different provenance).
  std::string brick = "64", codec = "lz4", shuffle = "auto", layout = "hilbert", filter = "mean";
  std::string sub_brick_stats = "auto";
  std::uint32_t ghost = 1, quantize = 0;
  std::uint64_t seed = 0;
  std::uint64_t memory = 0;  // 0: the library's default budget
  unsigned threads = 0;      // 0: all cores
  bool fsync = false;
  // The stream's own.
  std::uint64_t queue = 0;              // 0: min(256 MiB, two steps), at least 2 MiB
  std::optional<std::string> manifest;  // unset: derived from the pattern; "none": no manifest
  std::string writer;                   // the manifest's "writer" (empty: "brickfmt-stream VERSION")
};

// One key=value (keys as in brickfmt/stream.h). Errors: kInvalidArgument naming the key.
Status set_stream_setting(StreamSettings& settings, std::string_view key, std::string_view value);
// "key=value;key=value". Errors: kInvalidArgument naming the pair.
Status parse_stream_settings(StreamSettings& settings, std::string_view list);

// The builder's options for these settings, as brick-convert derives them from its command
// line, with brick-convert's provenance (converter, converter_settings, withheld_metadata)
// in extra_metadata. Errors: kInvalidArgument.
Result<BuildOptions> to_build_options(const StreamSettings& settings);

// The source metadata brick-convert's raw importer records for a little-endian dump with no
// header (its file name is withheld by brick-convert's privacy filter, and counted).
Metadata raw_dump_metadata();

}  // namespace brickfmt::detail
