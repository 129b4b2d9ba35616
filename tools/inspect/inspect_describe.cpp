#include <cmath>
#include <cstdio>

#include "cli_common.hpp"
#include "inspect_actions.hpp"

namespace brickinspect {

using nlohmann::json;
using namespace brickfmt;

json scalar_json(VoxelType t, const ScalarBits& s) {
  switch (t) {
    case VoxelType::kU8:
      return s.as<std::uint8_t>();
    case VoxelType::kI8:
      return s.as<std::int8_t>();
    case VoxelType::kU16:
      return s.as<std::uint16_t>();
    case VoxelType::kI16:
      return s.as<std::int16_t>();
    case VoxelType::kU32:
      return s.as<std::uint32_t>();
    case VoxelType::kI32:
      return s.as<std::int32_t>();
    case VoxelType::kU64:
      return s.as<std::uint64_t>();
    case VoxelType::kI64:
      return s.as<std::int64_t>();
    case VoxelType::kF32:
    case VoxelType::kF64: {
      const double v = scalar_to_double(t, s);
      if (std::isfinite(v)) return v;
      return scalar_to_string(t, s);  // JSON has no NaN/Infinity: "nan", "inf", "-inf"
    }
  }
  return nullptr;
}

namespace {

json vec(const Vec3u& v) { return json::array({v[0], v[1], v[2]}); }
json vec(const Vec3d& v) { return json::array({v[0], v[1], v[2]}); }

std::uint64_t level_stored_bytes(const Reader& r, std::size_t k) {
  std::uint64_t n = 0;
  for (const auto& b : r.bricks(k)) n += b.stored_bytes;
  return n;
}

// Per component, the value range over the finest level's bricks.
std::pair<std::vector<ScalarBits>, std::vector<ScalarBits>> value_range(const Reader& r) {
  const auto& d = r.description();
  const VoxelType t = d.volume.type;
  std::vector<ScalarBits> lo(d.volume.components), hi(d.volume.components);
  std::vector<bool> seen(d.volume.components, false);
  for (const auto& b : r.bricks(0)) {
    for (std::uint32_t c = 0; c < d.volume.components; ++c) {
      const double mn = scalar_to_double(t, b.min[c]), mx = scalar_to_double(t, b.max[c]);
      if (std::isnan(mn)) continue;
      if (!seen[c] || mn < scalar_to_double(t, lo[c])) lo[c] = b.min[c];
      if (!seen[c] || mx > scalar_to_double(t, hi[c])) hi[c] = b.max[c];
      seen[c] = true;
    }
  }
  return {lo, hi};
}

}  // namespace

json describe_json(const Reader& r) {
  const auto& d = r.description();
  const auto& v = d.volume;
  json j;
  j["format_version"] = std::to_string(d.version_major) + "." + std::to_string(d.version_minor);
  j["dims"] = vec(v.dims);
  j["voxel_type"] = voxel_type_name(v.type);
  j["components"] = v.components;
  j["spacing"] = vec(v.spacing);
  j["origin"] = vec(v.origin);
  j["brick_inner"] = vec(d.brick_inner);
  j["ghost"] = d.ghost;
  j["codec"] = to_string(d.codec);
  j["layout"] = layout_name(d.layout);
  j["layout_seed"] = d.layout_seed;
  j["filter"] = downsample_filter_name(d.downsample);
  j["file_bytes"] = r.file_bytes();
  if (d.lossy) {
    // The error bound the file records (format 1.2): absolute, against the lossless values.
    const LossyInfo& l = *d.lossy;
    json lossy = {{"method", lossy_method_name(l.method)},
                  {"nominal_bound", l.nominal_bound},
                  {"max_abs_error", l.max_abs_error},
                  {"lossy_bricks", l.lossy_bricks},
                  {"level_max_abs_error", l.level_max_abs_error}};
    if (l.method == LossyMethod::kQuantize) lossy["bits"] = l.bits;
    if (l.method == LossyMethod::kZfpAccuracy) lossy["tolerance"] = l.nominal_bound;
    j["lossy"] = lossy;
  } else {
    j["lossy"] = nullptr;
  }
  std::uint64_t stored = 0, bricks = 0, constant = 0;
  json levels = json::array();
  for (std::size_t k = 0; k < r.level_count(); ++k) {
    const auto& lv = r.level(k);
    const std::uint64_t s = level_stored_bytes(r, k);
    std::uint64_t c = 0;
    for (const auto& b : r.bricks(k)) c += b.is_constant();
    stored += s;
    bricks += r.bricks(k).size();
    constant += c;
    levels.push_back({{"level", k},
                      {"dims", vec(lv.dims)},
                      {"factors", vec(lv.factors)},
                      {"spacing", vec(lv.spacing)},
                      {"origin", vec(lv.origin)},
                      {"brick_grid", vec(lv.brick_grid)},
                      {"bricks", r.bricks(k).size()},
                      {"constant_bricks", c},
                      {"stored_bytes", s}});
  }
  const std::uint64_t raw0 = product(v.dims) * v.voxel_bytes();
  j["stored_bytes"] = stored;
  j["bricks"] = bricks;
  j["constant_bricks"] = constant;
  j["input_bytes"] = raw0;
  j["compression_ratio"] = r.file_bytes() ? double(raw0) / double(r.file_bytes()) : 0.0;
  auto [lo, hi] = value_range(r);
  json range = json::array();
  for (std::uint32_t c = 0; c < v.components; ++c)
    range.push_back({scalar_json(v.type, lo[c]), scalar_json(v.type, hi[c])});
  j["value_range"] = range;
  j["levels"] = levels;
  json meta = json::object();
  for (const auto& [k, val] : v.metadata) meta[k] = val;
  j["metadata"] = meta;
  return j;
}

void print_summary(const Reader& r, const std::string& path) {
  const json j = describe_json(r);
  const auto& d = r.description();
  const auto& v = d.volume;
  std::printf("%s: brickfmt %s, %s\n", path.c_str(), j["format_version"].get<std::string>().c_str(),
              brickcli::format_bytes(r.file_bytes()).c_str());
  std::printf("  volume    %llu x %llu x %llu, %s x %u, spacing %g x %g x %g, origin %g, %g, %g\n",
              (unsigned long long)v.dims[0], (unsigned long long)v.dims[1], (unsigned long long)v.dims[2],
              voxel_type_name(v.type), v.components, v.spacing[0], v.spacing[1], v.spacing[2], v.origin[0], v.origin[1],
              v.origin[2]);
  std::printf("  bricks    %llu x %llu x %llu inner, ghost %u, codec %s, layout %s, filter %s\n",
              (unsigned long long)d.brick_inner[0], (unsigned long long)d.brick_inner[1],
              (unsigned long long)d.brick_inner[2], d.ghost, to_string(d.codec).c_str(), layout_name(d.layout),
              downsample_filter_name(d.downsample));
  if (d.lossy) {
    const LossyInfo& l = *d.lossy;
    if (l.method == LossyMethod::kZfpAccuracy) {
      std::printf(
          "  lossy     zfp fixed accuracy, tolerance %g; max |error| %g (every voxel, all levels); %llu lossy bricks\n",
          l.nominal_bound, l.max_abs_error, (unsigned long long)l.lossy_bricks);
    } else {
      std::printf(
          "  lossy     quantized to %u bits per brick (largest scale/2 %g); max |error| %g (every voxel, all levels); "
          "%llu lossy bricks\n",
          unsigned{l.bits}, l.nominal_bound, l.max_abs_error, (unsigned long long)l.lossy_bricks);
    }
  }
  std::printf("  size      %s raw level 0 -> %s file, ratio %.2f; %llu bricks, %llu constant\n",
              brickcli::format_bytes(j["input_bytes"].get<std::uint64_t>()).c_str(),
              brickcli::format_bytes(r.file_bytes()).c_str(), j["compression_ratio"].get<double>(),
              (unsigned long long)j["bricks"].get<std::uint64_t>(),
              (unsigned long long)j["constant_bricks"].get<std::uint64_t>());
  for (std::uint32_t c = 0; c < v.components; ++c) {
    std::printf("  range     component %u: %s .. %s\n", c, j["value_range"][c][0].dump().c_str(),
                j["value_range"][c][1].dump().c_str());
  }
  std::printf("  levels    %-5s %-22s %-12s %-22s %-14s %s\n", "level", "dims", "factors", "spacing", "bricks",
              "stored");
  for (const auto& lv : j["levels"]) {
    char dims[64], fac[48], sp[64], grid[48];
    std::snprintf(dims, sizeof dims, "%llux%llux%llu", (unsigned long long)lv["dims"][0].get<std::uint64_t>(),
                  (unsigned long long)lv["dims"][1].get<std::uint64_t>(),
                  (unsigned long long)lv["dims"][2].get<std::uint64_t>());
    std::snprintf(fac, sizeof fac, "%llu,%llu,%llu", (unsigned long long)lv["factors"][0].get<std::uint64_t>(),
                  (unsigned long long)lv["factors"][1].get<std::uint64_t>(),
                  (unsigned long long)lv["factors"][2].get<std::uint64_t>());
    std::snprintf(sp, sizeof sp, "%.4gx%.4gx%.4g", lv["spacing"][0].get<double>(), lv["spacing"][1].get<double>(),
                  lv["spacing"][2].get<double>());
    std::snprintf(grid, sizeof grid, "%llux%llux%llu", (unsigned long long)lv["brick_grid"][0].get<std::uint64_t>(),
                  (unsigned long long)lv["brick_grid"][1].get<std::uint64_t>(),
                  (unsigned long long)lv["brick_grid"][2].get<std::uint64_t>());
    std::printf("            %-5d %-22s %-12s %-22s %-14s %s\n", lv["level"].get<int>(), dims, fac, sp, grid,
                brickcli::format_bytes(lv["stored_bytes"].get<std::uint64_t>()).c_str());
  }
  if (!v.metadata.empty()) {
    std::printf("  metadata\n");
    for (const auto& [k, val] : v.metadata) std::printf("            %s = %s\n", k.c_str(), val.c_str());
  }
}

namespace {

// A record's "min" and "max": one value for one component, else one per component.
void add_range(json& entry, const VolumeDesc& v, const std::array<ScalarBits, 4>& min,
               const std::array<ScalarBits, 4>& max) {
  json mn = json::array(), mx = json::array();
  for (std::uint32_t c = 0; c < v.components; ++c) {
    mn.push_back(scalar_json(v.type, min[c]));
    mx.push_back(scalar_json(v.type, max[c]));
  }
  entry["min"] = v.components == 1 ? mn[0] : mn;
  entry["max"] = v.components == 1 ? mx[0] : mx;
}

// Brick i of a level's scanline order as its grid position.
Vec3u grid_position(std::uint64_t i, const Vec3u& g) { return {i % g[0], (i / g[0]) % g[1], i / g[0] / g[1]}; }

}  // namespace

json bricks_json(const Reader& r) {
  const VolumeDesc& v = r.description().volume;
  json out = json::array();
  for (std::size_t k = 0; k < r.level_count(); ++k) {
    const auto bricks = r.bricks(k);
    for (std::uint64_t i = 0; i < bricks.size(); ++i) {
      const BrickRecord& b = bricks[i];
      const Vec3u p = grid_position(i, r.level(k).brick_grid);
      json e{{"level", k},
             {"x", p[0]},
             {"y", p[1]},
             {"z", p[2]},
             {"offset", b.offset},
             {"stored_bytes", b.stored_bytes},
             {"codec", codec_name(b.codec)},
             {"shuffle", (b.filters & kFilterShuffle) != 0},
             {"quantize", (b.filters & kFilterQuantize8)    ? 8
                          : (b.filters & kFilterQuantize16) ? 16
                                                            : 0},
             {"constant", b.is_constant()},
             {"checksum", b.checksum}};
      add_range(e, v, b.min, b.max);
      out.push_back(std::move(e));
    }
  }
  return out;
}

json rebricked_bricks_json(const Reader& r, const RebrickedView& view) {
  const VolumeDesc& v = r.description().volume;
  json out = json::array();
  for (std::size_t k = 0; k < view.level_count(); ++k) {
    const Vec3u g = view.level(k).brick_grid;
    for (std::uint64_t i = 0; i < product(g); ++i) {
      const Vec3u p = grid_position(i, g);
      const RebrickedRecord rec = view.record(k, p);
      json e{{"level", k}, {"x", p[0]}, {"y", p[1]}, {"z", p[2]}, {"exact", rec.exact}};
      add_range(e, v, rec.min, rec.max);
      out.push_back(std::move(e));
    }
  }
  return out;
}

void print_bricks_table(const json& bricks) {
  std::printf("%-5s %-6s %-6s %-6s %-14s %-12s %-6s %-8s %-s\n", "level", "x", "y", "z", "offset", "stored", "codec",
              "const", "min..max");
  for (const auto& e : bricks) {
    std::printf("%-5d %-6llu %-6llu %-6llu %-14llu %-12llu %-6s %-8s %s..%s\n", e["level"].get<int>(),
                (unsigned long long)e["x"].get<std::uint64_t>(), (unsigned long long)e["y"].get<std::uint64_t>(),
                (unsigned long long)e["z"].get<std::uint64_t>(), (unsigned long long)e["offset"].get<std::uint64_t>(),
                (unsigned long long)e["stored_bytes"].get<std::uint64_t>(), e["codec"].get<std::string>().c_str(),
                e["constant"].get<bool>() ? "yes" : "no", e["min"].dump().c_str(), e["max"].dump().c_str());
  }
}

}  // namespace brickinspect
