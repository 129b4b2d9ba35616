// resolve_build_options: a BuildOptions description completed and checked for one
// volume, with the library's defaults (the ones brick-convert documents) filled in.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>

#include "brickfmt/builder.hpp"
#include "codec/codec.hpp"
#include "format/index_codec.hpp"

namespace brickfmt {
namespace {

constexpr std::size_t kMaxMetadataEntries = 1000000;

Status check_levels(const VolumeDesc& volume, const Vec3u& brick_inner) {
  const std::vector<LevelGeometry> levels = plan_levels(volume.dims, volume.spacing, volume.origin, brick_inner);
  for (const LevelGeometry& lv : levels) {
    for (int a = 0; a < 3; ++a) {
      if (!std::isfinite(lv.spacing[a]) || !std::isfinite(lv.origin[a])) {
        return invalid_argument("spacing " + std::to_string(volume.spacing[a]) + " times the downsampling factor " +
                                std::to_string(lv.factors[a]) + " is not a finite number");
      }
    }
  }
  if (voxel_type_size(volume.type) <= 2) {
    const Vec3u& f = levels.back().factors;
    if (static_cast<long double>(f[0]) * static_cast<long double>(f[1]) * static_cast<long double>(f[2]) >
        static_cast<long double>(std::uint64_t{1} << 47)) {
      return invalid_argument("more than 2^47 voxels would fall under one coarse voxel; use a larger brick");
    }
  }
  return Status::ok();
}

// The file's metadata is the source's with extra_metadata added, each key once (the last
// value wins), as resolve_build_plan makes it.
Status check_metadata(const Metadata& source, const Metadata& extra) {
  Metadata with_extra = source;
  for (const auto& [k, v] : extra) set_metadata(with_extra, k, v);
  Metadata merged;
  for (const auto& [k, v] : with_extra) set_metadata(merged, k, v);
  if (merged.size() > kMaxMetadataEntries) return invalid_argument("more than a million metadata entries");
  for (const auto& [k, v] : merged) {
    if (k.size() > detail::kMaxMetadataKeyBytes || v.size() > detail::kMaxMetadataValueBytes) {
      return invalid_argument("metadata key '" + k.substr(0, 64) + "' or its value is longer than 64 KiB / 16 MiB");
    }
  }
  return Status::ok();
}

// Unset: one table of kAutoSubBrickInner (capped at the brick) when the bricks are larger,
// for lossless chains. Set: the shapes checked and made unique, in the order given.
Result<std::vector<SubBrickShape>> resolve_sub_bricks(const BuildOptions& o, const std::string& lossy_part) {
  std::vector<SubBrickShape> out;
  if (!o.sub_brick_stats) {
    const bool larger =
        std::any_of(o.brick_inner.begin(), o.brick_inner.end(), [](std::uint64_t b) { return b > kAutoSubBrickInner; });
    if (larger && lossy_part.empty()) {
      SubBrickShape s;
      for (int a = 0; a < 3; ++a) s.inner[a] = std::min(kAutoSubBrickInner, o.brick_inner[a]);
      s.ghost = o.ghost;
      out.push_back(s);
    }
    return out;
  }
  if (!o.sub_brick_stats->empty() && !lossy_part.empty()) {
    return invalid_argument(lossy_part +
                            ": sub-brick statistics are not available for lossy files (they would describe "
                            "the lossless values); rebricked views compute min/max from the decoded bricks instead");
  }
  for (const SubBrickShape& s : *o.sub_brick_stats) {
    BRICKFMT_RETURN_IF_ERROR(validate_brick_shape(s.inner, s.ghost));
    for (int a = 0; a < 3; ++a) {
      if (s.inner[a] > o.brick_inner[a]) {
        return invalid_argument("sub-brick size " + std::to_string(s.inner[a]) + " is larger than the brick size " +
                                std::to_string(o.brick_inner[a]));
      }
    }
    if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  }
  return out;
}

}  // namespace

std::uint64_t default_memory_budget() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGESIZE);
  const std::uint64_t physical = pages > 0 && page > 0 ? std::uint64_t(pages) * std::uint64_t(page) : (8ull << 30);
  return std::min<std::uint64_t>(2ull << 30, physical / 4);
}

Result<BuildOptions> resolve_build_options(const VolumeDesc& volume, const BuildOptions& o) {
  BRICKFMT_RETURN_IF_ERROR(validate_volume_geometry(volume.dims, volume.spacing, volume.origin));
  BRICKFMT_RETURN_IF_ERROR(validate_brick_shape(o.brick_inner, o.ghost));
  if (volume.components < 1 || volume.components > 4) {
    return invalid_argument("components must be 1..4, got " + std::to_string(volume.components));
  }
  BRICKFMT_RETURN_IF_ERROR(check_levels(volume, o.brick_inner));
  BRICKFMT_RETURN_IF_ERROR(check_metadata(volume.metadata, o.extra_metadata));
  BuildOptions r = o;
  BRICKFMT_ASSIGN_OR_RETURN(r.chain, resolve_codec_chain(o.chain, volume.type));
  const std::string lossy_part = r.chain.lossy() ? detail::lossy_part_name(r.chain) : std::string();
  BRICKFMT_ASSIGN_OR_RETURN(r.sub_brick_stats, resolve_sub_bricks(o, lossy_part));
  if (r.memory_budget == 0) r.memory_budget = default_memory_budget();
  if (r.threads == 0) r.threads = std::max(1u, std::thread::hardware_concurrency());
  return r;
}

}  // namespace brickfmt
