#include "zarr_view.hpp"

#include <algorithm>

#include "chunk_extract.hpp"
#include "precomputed_view.hpp"
#include "spatial_units.hpp"

namespace brickserve {

using namespace brickfmt;

std::string zarr_dtype(VoxelType t) {
  const char kind = voxel_type_is_float(t) ? 'f' : voxel_type_is_signed(t) ? 'i' : 'u';
  const std::size_t s = voxel_type_size(t);
  return std::string(s == 1 ? "|" : "<") + kind + std::to_string(s);
}

ZarrView::ZarrView(const Reader& reader, std::string name)
    : reader_(reader), name_(std::move(name)), components_(reader.description().volume.components) {}

Vec3u ZarrView::chunk_dims(std::size_t level) const {
  const Vec3u& inner = reader_.description().brick_inner;
  const Vec3u& dims = reader_.level(level).dims;
  return {std::min(inner[0], dims[0]), std::min(inner[1], dims[1]), std::min(inner[2], dims[2])};
}

nlohmann::json ZarrView::zattrs() const {
  const FileDescription& d = reader_.description();
  const SpatialUnit unit = spatial_unit_of(d.volume.metadata);
  nlohmann::json axes = nlohmann::json::array();
  if (components_ > 1) axes.push_back({{"name", "c"}, {"type", "channel"}});
  for (const char* n : {"z", "y", "x"}) {
    nlohmann::json a = {{"name", n}, {"type", "space"}};
    if (unit.known) a["unit"] = unit.ome_name;
    axes.push_back(std::move(a));
  }
  nlohmann::json datasets = nlohmann::json::array();
  for (std::size_t k = 0; k < reader_.level_count(); ++k) {
    const LevelGeometry& lv = reader_.level(k);
    nlohmann::json scale = nlohmann::json::array(), translation = nlohmann::json::array();
    if (components_ > 1) {
      scale.push_back(1.0);
      translation.push_back(0.0);
    }
    for (int a = 2; a >= 0; --a) {
      scale.push_back(lv.spacing[a]);
      translation.push_back(lv.origin[a]);
    }
    datasets.push_back(
        {{"path", std::to_string(k)},
         {"coordinateTransformations",
          {{{"type", "scale"}, {"scale", scale}}, {{"type", "translation"}, {"translation", translation}}}}});
  }
  nlohmann::json ms = {{"version", "0.4"},
                       {"name", name_},
                       {"axes", std::move(axes)},
                       {"datasets", std::move(datasets)},
                       {"type", downsample_filter_name(d.downsample)},
                       {"metadata",
                        {{"method", std::string("brickfmt ") + downsample_filter_name(d.downsample) + " downsampling"},
                         {"description",
                          "levels of a .brick file: each axis halved only while that keeps voxels "
                          "closer to isotropic; exact per-level spacing and voxel-centre origin"}}}};
  return {{"multiscales", {std::move(ms)}},
          {"brickfmt",
           {{"stored_type", voxel_type_name(d.volume.type)},
            {"spatial_unit", unit.known ? unit.ome_name : ""},
            {"levels", reader_.level_count()}}}};
}

nlohmann::json ZarrView::zarray(std::size_t level, ZarrCompressor compressor, int gzip_level) const {
  const LevelGeometry& lv = reader_.level(level);
  const Vec3u c = chunk_dims(level);
  nlohmann::json shape = nlohmann::json::array(), chunks = nlohmann::json::array();
  if (components_ > 1) {
    shape.push_back(components_);
    chunks.push_back(components_);
  }
  for (int a = 2; a >= 0; --a) {
    shape.push_back(lv.dims[a]);
    chunks.push_back(c[a]);
  }
  const VoxelType t = reader_.description().volume.type;
  return {{"zarr_format", 2},
          {"shape", shape},
          {"chunks", chunks},
          {"dtype", zarr_dtype(t)},
          {"compressor", compressor == ZarrCompressor::kNone ? nlohmann::json(nullptr)
                                                             : nlohmann::json{{"id", "gzip"}, {"level", gzip_level}}},
          {"fill_value", voxel_type_is_float(t) ? nlohmann::json(0.0) : nlohmann::json(0)},
          {"order", "C"},
          {"filters", nullptr},
          {"dimension_separator", "/"}};
}

nlohmann::json ZarrView::array_zattrs() const {
  return components_ > 1 ? nlohmann::json{{"_ARRAY_DIMENSIONS", {"c", "z", "y", "x"}}}
                         : nlohmann::json{{"_ARRAY_DIMENSIONS", {"z", "y", "x"}}};
}

std::optional<Vec3u> ZarrView::parse_chunk_key(std::size_t level, const std::vector<std::string>& key) const {
  if (key.size() != rank()) return std::nullopt;
  std::size_t at = 0;
  if (components_ > 1) {
    if (key[0] != "0") return std::nullopt;
    at = 1;
  }
  const Vec3u& grid = reader_.level(level).brick_grid;
  Vec3u pos{};
  for (int a = 2; a >= 0; --a, ++at) {
    const auto v = parse_canonical_uint(key[at]);
    if (!v || *v >= grid[a]) return std::nullopt;
    pos[a] = *v;
  }
  return pos;
}

std::string ZarrView::chunk_key(const Vec3u& pos) const {
  return std::string(components_ > 1 ? "0/" : "") + std::to_string(pos[2]) + "/" + std::to_string(pos[1]) + "/" +
         std::to_string(pos[0]);
}

Result<std::string> ZarrView::chunk(BrickCache& cache, std::size_t level, const Vec3u& pos) const {
  return extract_chunk(cache, {level, pos, reader_.description().volume.type, chunk_dims(level)});
}

}  // namespace brickserve
