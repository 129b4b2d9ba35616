#include "precomputed_view.hpp"

#include <limits>

#include "chunk_extract.hpp"
#include "spatial_units.hpp"

namespace brickserve {

using namespace brickfmt;

namespace {

const char* neuroglancer_type_name(VoxelType t) {
  switch (t) {
    case VoxelType::kU8:
      return "uint8";
    case VoxelType::kI8:
      return "int8";
    case VoxelType::kU16:
      return "uint16";
    case VoxelType::kI16:
      return "int16";
    case VoxelType::kU32:
      return "uint32";
    case VoxelType::kI32:
      return "int32";
    case VoxelType::kU64:
      return "uint64";
    case VoxelType::kF32:
      return "float32";
    default:
      return nullptr;  // int64, float64: not Neuroglancer types
  }
}

// Whether every value the file stores (all levels, all components) fits in int32.
bool int64_values_fit_int32(const Reader& r) {
  const std::uint32_t comps = r.description().volume.components;
  for (std::size_t k = 0; k < r.level_count(); ++k) {
    for (const BrickRecord& rec : r.bricks(k)) {
      for (std::uint32_t c = 0; c < comps; ++c) {
        if (rec.min[c].as<std::int64_t>() < std::numeric_limits<std::int32_t>::min() ||
            rec.max[c].as<std::int64_t>() > std::numeric_limits<std::int32_t>::max()) {
          return false;
        }
      }
    }
  }
  return true;
}

}  // namespace

std::optional<std::uint64_t> parse_canonical_uint(const std::string& s) {
  if (s.empty() || s.size() > 20 || (s.size() > 1 && s[0] == '0')) return std::nullopt;
  std::uint64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return std::nullopt;
    const std::uint64_t d = static_cast<std::uint64_t>(c - '0');
    if (v > (UINT64_MAX - d) / 10) return std::nullopt;
    v = v * 10 + d;
  }
  return v;
}

PrecomputedView::PrecomputedView(const Reader& reader) : reader_(reader) {
  const VoxelType t = reader.description().volume.type;
  served_type_ = t;
  if (t == VoxelType::kF64) {
    served_type_ = VoxelType::kF32;
    warnings_.push_back(
        "float64 volume served as float32 (Neuroglancer has no float64): values are rounded to the nearest float32, "
        "magnitudes above 3.4028235e38 become infinite; read the .brick file or the OME-Zarr view for exact values");
  } else if (t == VoxelType::kI64) {
    if (int64_values_fit_int32(reader)) {
      served_type_ = VoxelType::kI32;
      warnings_.push_back(
          "int64 volume served as int32 (Neuroglancer has no int64); every stored value fits, so "
          "the values are exact");
    } else {
      served_type_ = VoxelType::kF32;
      warnings_.push_back(
          "int64 volume served as float32 (Neuroglancer has no int64, and the values exceed int32): "
          "values beyond 2^24 in magnitude are rounded");
    }
  }
  const SpatialUnit unit = spatial_unit_of(reader.description().volume.metadata);
  if (!unit.known) {
    warnings_.push_back(unit.as_stored.empty()
                            ? "the file names no spatial unit; spacing taken as millimetres"
                            : "unknown spatial unit '" + unit.as_stored + "'; spacing taken as millimetres");
  }
}

nlohmann::json PrecomputedView::info(const std::vector<ShardingSpec>& sharding) const {
  const FileDescription& d = reader_.description();
  const SpatialUnit unit = spatial_unit_of(d.volume.metadata);
  nlohmann::json scales = nlohmann::json::array();
  for (std::size_t k = 0; k < reader_.level_count(); ++k) {
    const LevelGeometry& lv = reader_.level(k);
    nlohmann::json s = {
        {"key", scale_key(k)},
        {"size", {lv.dims[0], lv.dims[1], lv.dims[2]}},
        {"resolution",
         {lv.spacing[0] * unit.nanometres, lv.spacing[1] * unit.nanometres, lv.spacing[2] * unit.nanometres}},
        {"voxel_offset", {0, 0, 0}},
        {"chunk_sizes", {{d.brick_inner[0], d.brick_inner[1], d.brick_inner[2]}}},
        {"encoding", "raw"},
    };
    if (k < sharding.size()) s["sharding"] = sharding[k].to_json();
    scales.push_back(std::move(s));
  }
  const bool labels =
      d.downsample == DownsampleFilter::kMode && d.volume.components == 1 && !voxel_type_is_float(served_type_);
  const Vec3d& o = d.volume.origin;
  const Vec3d& sp = d.volume.spacing;
  nlohmann::json j = {
      {"@type", "neuroglancer_multiscale_volume"},
      {"type", labels ? "segmentation" : "image"},
      {"data_type", neuroglancer_type_name(served_type_)},
      {"num_channels", d.volume.components},
      {"scales", std::move(scales)},
  };
  j["brickfmt"] = {
      {"stored_type", voxel_type_name(d.volume.type)},
      {"spatial_unit", unit.known ? unit.ome_name : "millimeter (assumed)"},
      {"physical_corner", {o[0] - sp[0] / 2, o[1] - sp[1] / 2, o[2] - sp[2] / 2}},
      {"note", "Neuroglancer coordinate = physical position - physical_corner, in nm"},
      {"warnings", warnings_},
  };
  return j;
}

std::string PrecomputedView::chunk_name(std::size_t level, const Vec3u& pos) const {
  const Box b = brick_inner_box(reader_.level(level).dims, reader_.description().brick_inner, pos);
  std::string s;
  for (int a = 0; a < 3; ++a) {
    if (a) s += '_';
    s += std::to_string(b.lo[a]) + "-" + std::to_string(b.hi[a]);
  }
  return s;
}

std::optional<std::size_t> PrecomputedView::parse_scale_key(const std::string& key) const {
  const auto k = parse_canonical_uint(key);
  if (!k || *k >= reader_.level_count()) return std::nullopt;
  return static_cast<std::size_t>(*k);
}

std::optional<Vec3u> PrecomputedView::parse_chunk_name(std::size_t level, const std::string& name) const {
  if (name.size() > 3 * 43) return std::nullopt;
  const Vec3u& inner = reader_.description().brick_inner;
  const Vec3u& grid = reader_.level(level).brick_grid;
  Vec3u pos{};
  std::size_t at = 0;
  for (int a = 0; a < 3; ++a) {
    const std::size_t end = a < 2 ? name.find('_', at) : name.size();
    if (end == std::string::npos) return std::nullopt;
    const std::string part = name.substr(at, end - at);
    const std::size_t dash = part.find('-');
    if (dash == std::string::npos) return std::nullopt;
    const auto lo = parse_canonical_uint(part.substr(0, dash));
    if (!lo || *lo % inner[a] != 0 || *lo / inner[a] >= grid[a]) return std::nullopt;
    pos[a] = *lo / inner[a];
    at = end + 1;
  }
  if (chunk_name(level, pos) != name) return std::nullopt;  // the upper bounds must be the true ones
  return pos;
}

Result<std::string> PrecomputedView::chunk(BrickCache& cache, std::size_t level, const Vec3u& pos) const {
  return extract_chunk(cache, {level, pos, served_type_, inner_extent(reader_, level, pos)});
}

}  // namespace brickserve
