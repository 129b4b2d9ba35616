// Pieces every importer shares: header text parsing, paths, byte order, and the
// checks each header value passes before anything is sized from it.
//
//   BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, desc.voxel_bytes()));
//   if (swap) swap_bytes(out, voxel_type_size(desc.type));
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "brickfmt/geometry.hpp"
#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"
#include "volume_input.hpp"

namespace brickconv::detail {

// Limits on what a header may declare. Extents per axis are the format's own
// (brickfmt::kMaxAxisExtent, 2^40: an importer accepts every volume a .brick
// file can hold); the bytes in all are bounded too, so that every size product
// (dims x voxel bytes) stays far from overflow.
inline constexpr std::uint64_t kMaxVolumeBytes = std::uint64_t{1} << 52;
// Headers are small; anything larger is not a header (LIST forms need room).
inline constexpr std::size_t kMaxHeaderBytes = std::size_t{16} << 20;
// Files named by one LIST or pattern (one per slice of a 2^31-slice volume is absurd).
inline constexpr std::uint64_t kMaxDataFiles = std::uint64_t{1} << 20;

inline constexpr bool kHostBigEndian = std::endian::native == std::endian::big;

// --- text ---------------------------------------------------------------
std::string_view trim(std::string_view s);
std::string to_lower(std::string_view s);
bool iequals(std::string_view a, std::string_view b);
bool ends_with_ci(std::string_view s, std::string_view suffix);
// Whitespace-separated tokens.
std::vector<std::string_view> split_ws(std::string_view s);
// Splits text into lines; accepts \n and \r\n.
std::vector<std::string_view> split_lines(std::string_view text);
// Whole-token numbers; nullopt when the token is not exactly one number.
std::optional<std::int64_t> parse_int(std::string_view s);
std::optional<std::uint64_t> parse_uint(std::string_view s);
std::optional<double> parse_double(std::string_view s);  // also nan, inf
// Appends whitespace-separated unsigned integers; false (nothing appended)
// when a token is not one.
bool append_uints(std::string_view s, std::vector<std::uint64_t>& out);
// A list of numbers separated by whitespace and/or commas.
std::optional<std::vector<double>> parse_doubles(std::string_view s);
// Shortest text that reads back as the same double.
std::string format_double(double v);
std::string format_doubles(std::span<const double> v);
// "7x5x3".
std::string format_dims(const brickfmt::Vec3u& dims);
// Metadata values from files are cut at 4096 characters (with "..."): a
// header may carry megabytes of text (attributes, descriptions).
std::string clip_text(std::string s);

// --- paths --------------------------------------------------------------
std::string base_name(const std::string& path);
// `name` as written in a header, relative to the header's directory unless absolute.
std::string resolve_beside(const std::string& header_path, const std::string& name);
// Expands a file pattern with one printf-style integer conversion ("slice%03d.raw")
// for i = first, first + step, ... up to last (inclusive; step may be negative).
// Only %d/%i/%u with flags 0,-,+,space and a width are accepted: the pattern
// comes from an untrusted file, so it is never handed to printf.
brickfmt::Result<std::vector<std::string>> expand_file_pattern(const std::string& header_path, std::string_view pattern,
                                                               std::int64_t first, std::int64_t last,
                                                               std::int64_t step);

// --- volume checks ------------------------------------------------------
// Every extent in 1..brickfmt::kMaxAxisExtent and the byte size within kMaxVolumeBytes.
brickfmt::Status check_volume_size(const std::string& path, const brickfmt::Vec3u& dims, std::size_t voxel_bytes);
// Spacing must be finite and > 0: takes |s|, replaces 0 or non-finite by 1 and
// records why under "spacing_warning". Non-finite origins become 0 likewise.
void sanitize_geometry(brickfmt::VolumeDesc& desc);
// Applies the command-line overrides an importer with a header accepts (spacing;
// the header's value is kept as "header_spacing") and rejects ones that
// contradict the header (dims, type, components: kInvalidArgument). --endian
// and --offset describe headerless data only; a header's own values win.
brickfmt::Status apply_header_options(const std::string& path, const ImportOptions& options,
                                      brickfmt::VolumeDesc& desc);
// read_slab's argument checks: z range inside the volume, exact buffer size.
brickfmt::Status check_slab_request(const brickfmt::VolumeDesc& desc, std::uint64_t z0, std::uint64_t nz,
                                    std::size_t out_bytes);

// Normalised 3x3 axis directions: axis i's unit vector in world space is
// rows[i]. Recorded as "direction" (9 numbers, axis x first) by all importers.
std::string format_direction(const std::array<std::array<double, 3>, 3>& rows);

// --- bytes --------------------------------------------------------------
// Reverses the bytes of each `elem_size`-byte scalar in place.
void swap_bytes(std::span<std::byte> data, std::size_t elem_size);

}  // namespace brickconv::detail
