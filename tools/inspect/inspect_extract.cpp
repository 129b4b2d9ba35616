#include "atomic_output.hpp"
#include "inspect_actions.hpp"

namespace brickinspect {

using namespace brickfmt;

Status extract_level(const Reader& r, std::size_t level, const std::string& out) {
  if (level >= r.level_count()) {
    return invalid_argument("level " + std::to_string(level) + " does not exist (levels 0.." +
                            std::to_string(r.level_count() - 1) + ")");
  }
  const LevelGeometry& lv = r.level(level);
  BRICKFMT_ASSIGN_OR_RETURN(auto file, brickcli::AtomicOutput::create(out));
  // One brick row of slices at a time keeps memory at a slab, not a level.
  const std::uint64_t bz = r.description().brick_inner[2];
  std::vector<std::byte> slab;
  for (std::uint64_t z = 0; z < lv.dims[2]; z += bz) {
    const Box box{{0, 0, z}, {lv.dims[0], lv.dims[1], std::min(z + bz, lv.dims[2])}};
    slab.resize(box.voxels() * r.description().volume.voxel_bytes());
    BRICKFMT_RETURN_IF_ERROR(r.read_box(level, box, slab));
    BRICKFMT_RETURN_IF_ERROR(file.write(slab));
  }
  return file.commit();
}

namespace {

// Source: a Reader or a RebrickedView (the same brick calls).
template <class Source>
Status extract_brick_from(const Source& src, std::size_t level, const Vec3u& pos, const std::string& out) {
  if (level >= src.level_count()) return invalid_argument("level " + std::to_string(level) + " does not exist");
  const Vec3u& g = src.level(level).brick_grid;
  if (pos[0] >= g[0] || pos[1] >= g[1] || pos[2] >= g[2]) {
    return invalid_argument("brick position is outside level " + std::to_string(level) + "'s grid of " +
                            std::to_string(g[0]) + "x" + std::to_string(g[1]) + "x" + std::to_string(g[2]));
  }
  std::vector<std::byte> buf(src.brick_bytes(level, pos, true));
  BRICKFMT_RETURN_IF_ERROR(src.read_brick(level, pos, buf, true));
  BRICKFMT_ASSIGN_OR_RETURN(auto file, brickcli::AtomicOutput::create(out));
  BRICKFMT_RETURN_IF_ERROR(file.write(buf));
  return file.commit();
}

}  // namespace

Status extract_brick(const Reader& r, std::size_t level, const Vec3u& pos, const std::string& out) {
  return extract_brick_from(r, level, pos, out);
}

Status extract_brick(const RebrickedView& view, std::size_t level, const Vec3u& pos, const std::string& out) {
  return extract_brick_from(view, level, pos, out);
}

}  // namespace brickinspect
