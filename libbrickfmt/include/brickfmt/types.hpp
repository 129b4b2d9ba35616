// The vocabulary of a volume: voxel types, 3-vectors, and the description
// every importer fills in and every file carries.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "brickfmt/export.hpp"

namespace brickfmt {

// Pinned numeric IDs, written into files: never reorder or reuse.
enum class VoxelType : std::uint8_t {
  kU8 = 0,
  kI8 = 1,
  kU16 = 2,
  kI16 = 3,
  kU32 = 4,
  kI32 = 5,
  kU64 = 6,
  kI64 = 7,
  kF32 = 8,
  kF64 = 9,
};
inline constexpr int kVoxelTypeCount = 10;

// Bytes of one scalar (one component) of this type.
BRICKFMT_API std::size_t voxel_type_size(VoxelType t);
BRICKFMT_API bool voxel_type_is_float(VoxelType t);
BRICKFMT_API bool voxel_type_is_signed(VoxelType t);
// "uint8", "int8", "uint16", ..., "float32", "float64".
BRICKFMT_API const char* voxel_type_name(VoxelType t);
// Accepts the names above and the short forms u8 i8 u16 ... f32 f64, float, double.
BRICKFMT_API std::optional<VoxelType> parse_voxel_type(std::string_view name);
BRICKFMT_API bool voxel_type_from_id(std::uint8_t id, VoxelType* out);

using Vec3u = std::array<std::uint64_t, 3>;
using Vec3i = std::array<std::int64_t, 3>;
using Vec3d = std::array<double, 3>;

inline std::uint64_t product(const Vec3u& v) { return v[0] * v[1] * v[2]; }
inline std::uint64_t ceil_div(std::uint64_t a, std::uint64_t b) { return a / b + (a % b != 0); }

// Ordered key/value text. Keys are unique; order is kept as inserted.
using Metadata = std::vector<std::pair<std::string, std::string>>;
BRICKFMT_API void set_metadata(Metadata& m, std::string key, std::string value);
BRICKFMT_API const std::string* find_metadata(const Metadata& m, std::string_view key);

// What a volume is, independent of how it is stored.
// Voxels are laid out x fastest, then y, then z; components interleaved;
// little-endian in memory (importers normalise byte order on ingest).
struct VolumeDesc {
  Vec3u dims{0, 0, 0};
  VoxelType type = VoxelType::kU8;
  std::uint32_t components = 1;  // 1..4
  Vec3d spacing{1.0, 1.0, 1.0};  // distance between voxel centres per axis (> 0, finite)
  Vec3d origin{0.0, 0.0, 0.0};   // position of the centre of voxel (0,0,0)
  Metadata metadata;

  std::size_t voxel_bytes() const { return voxel_type_size(type) * components; }
};

}  // namespace brickfmt
