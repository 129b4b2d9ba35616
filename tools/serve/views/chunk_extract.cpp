#include "chunk_extract.hpp"

#include <bit>
#include <cstring>

namespace brickserve {

using namespace brickfmt;
static_assert(std::endian::native == std::endian::little, "chunks are written in host order, which must be little");

namespace {

template <class From, class To>
void convert_row(const std::byte* src, std::size_t stride, std::byte* dst, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    From v;
    std::memcpy(&v, src + i * stride, sizeof v);
    const To t = static_cast<To>(v);
    std::memcpy(dst + i * sizeof(To), &t, sizeof t);
  }
}

using RowFn = void (*)(const std::byte*, std::size_t, std::byte*, std::size_t);

template <class T>
void copy_row(const std::byte* src, std::size_t stride, std::byte* dst, std::size_t n) {
  if (stride == sizeof(T)) {
    std::memcpy(dst, src, n * sizeof(T));
  } else {
    for (std::size_t i = 0; i < n; ++i) std::memcpy(dst + i * sizeof(T), src + i * stride, sizeof(T));
  }
}

RowFn row_function(VoxelType from, VoxelType to) {
  if (from == to) {
    switch (voxel_type_size(from)) {
      case 1:
        return copy_row<std::uint8_t>;
      case 2:
        return copy_row<std::uint16_t>;
      case 4:
        return copy_row<std::uint32_t>;
      default:
        return copy_row<std::uint64_t>;
    }
  }
  if (from == VoxelType::kF64 && to == VoxelType::kF32) return convert_row<double, float>;
  if (from == VoxelType::kI64 && to == VoxelType::kI32) return convert_row<std::int64_t, std::int32_t>;
  if (from == VoxelType::kI64 && to == VoxelType::kF32) return convert_row<std::int64_t, float>;
  if (from == VoxelType::kU64 && to == VoxelType::kF32) return convert_row<std::uint64_t, float>;
  return nullptr;
}

}  // namespace

bool chunk_conversion_supported(VoxelType from, VoxelType to) { return row_function(from, to) != nullptr; }

Vec3u inner_extent(const Reader& reader, std::size_t level, const Vec3u& brick) {
  return brick_inner_box(reader.level(level).dims, reader.description().brick_inner, brick).extent();
}

Result<std::string> extract_chunk(BrickCache& cache, const ChunkRequest& req) {
  const Reader& reader = cache.reader();
  const FileDescription& d = reader.description();
  if (req.level >= reader.level_count()) return invalid_argument("no level " + std::to_string(req.level));
  const Vec3u& grid = reader.level(req.level).brick_grid;
  for (int a = 0; a < 3; ++a) {
    if (req.brick[a] >= grid[a]) return invalid_argument("brick outside level " + std::to_string(req.level));
  }
  const RowFn row = row_function(d.volume.type, req.out_type);
  if (!row)
    return unsupported("no conversion from " + std::string(voxel_type_name(d.volume.type)) + " to " +
                       voxel_type_name(req.out_type));
  const Vec3u inner = inner_extent(reader, req.level, req.brick);
  for (int a = 0; a < 3; ++a) {
    if (req.out_dims[a] < inner[a]) return internal_error("chunk smaller than its brick");
  }
  BRICKFMT_ASSIGN_OR_RETURN(auto brick, cache.get(req.level, req.brick));
  const std::size_t comps = d.volume.components, s = voxel_type_size(d.volume.type);
  const std::size_t out_s = voxel_type_size(req.out_type), voxel = s * comps;
  const std::uint64_t g = d.ghost;
  const Vec3u& bd = brick->dims;
  std::string out(product(req.out_dims) * comps * out_s, '\0');
  for (std::size_t c = 0; c < comps; ++c) {
    for (std::uint64_t z = 0; z < inner[2]; ++z) {
      for (std::uint64_t y = 0; y < inner[1]; ++y) {
        const std::size_t src = (((z + g) * bd[1] + (y + g)) * bd[0] + g) * voxel + c * s;
        const std::size_t dst = ((c * req.out_dims[2] + z) * req.out_dims[1] + y) * req.out_dims[0] * out_s;
        row(brick->data.data() + src, voxel, reinterpret_cast<std::byte*>(out.data()) + dst, inner[0]);
      }
    }
  }
  return out;
}

}  // namespace brickserve
