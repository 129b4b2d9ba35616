#include <cstring>

#include "brickfmt/rebrick.hpp"
#include "core/api_errors.hpp"
#include "format/scalar_traits.hpp"

namespace brickfmt {
namespace {

std::uint64_t clamp_to(std::int64_t v, std::uint64_t n) {
  if (v < 0) return 0;
  return static_cast<std::uint64_t>(v) >= n ? n - 1 : static_cast<std::uint64_t>(v);
}

// The part of a brick's stored box that lies inside the level (ghosts outside
// the level are clamped copies of it, so this region determines the brick).
Box clamped_region(const Vec3u& dims, const Vec3u& inner, std::uint32_t ghost, const Vec3u& pos) {
  const Box in = brick_inner_box(dims, inner, pos);
  Box r;
  for (int a = 0; a < 3; ++a) {
    r.lo[a] = in.lo[a] >= ghost ? in.lo[a] - ghost : 0;
    r.hi[a] = std::min(in.hi[a] + ghost, dims[a]);
  }
  return r;
}

}  // namespace

RebrickedView::RebrickedView(BrickCache& cache, const Vec3u& inner, std::uint32_t ghost)
    : cache_(&cache), reader_(&cache.reader()), inner_(inner), ghost_(ghost) {
  for (std::size_t k = 0; k < reader_->level_count(); ++k) {
    LevelGeometry lv = reader_->level(k);
    lv.brick_grid = brick_grid_for(lv.dims, inner);
    levels_.push_back(lv);
  }
  stats_ = reader_->find_sub_brick_stats(inner, ghost);
}

Result<RebrickedView> RebrickedView::create(BrickCache& cache, const Vec3u& inner, std::uint32_t ghost) try {
  const Vec3u& stored = cache.reader().description().brick_inner;
  BRICKFMT_RETURN_IF_ERROR(validate_brick_shape(inner, ghost));
  for (int a = 0; a < 3; ++a) {
    if (inner[a] > stored[a]) {
      return invalid_argument("rebricked inner size " + std::to_string(inner[a]) + " is larger than the stored " +
                              std::to_string(stored[a]) + "; rebricking serves bricks up to the stored size");
    }
  }
  return RebrickedView(cache, inner, ghost);
} catch (...) {
  return detail::status_from_exception("RebrickedView::create");
}

std::size_t RebrickedView::level_count() const { return levels_.size(); }

Vec3u RebrickedView::brick_dims(std::size_t k, const Vec3u& pos, bool with_ghosts) const {
  const LevelGeometry& lv = level(k);
  return with_ghosts ? brick_stored_dims(lv.dims, inner_, ghost_, pos) : brick_inner_box(lv.dims, inner_, pos).extent();
}

std::size_t RebrickedView::brick_bytes(std::size_t k, const Vec3u& pos, bool with_ghosts) const {
  return product(brick_dims(k, pos, with_ghosts)) * reader_->description().volume.voxel_bytes();
}

Status RebrickedView::gather(std::size_t k, const Box& box, std::byte* out) const {
  const FileDescription& d = reader_->description();
  const std::size_t vb = d.volume.voxel_bytes();
  const Vec3u& bi = d.brick_inner;
  const std::uint64_t G = d.ghost;
  const Vec3u ext = box.extent();
  const Vec3u& dims = levels_[k].dims;
  // One stored brick whose stored box (clamped to the level) holds the whole
  // region: copy from it alone (always the case when sizes divide and g ≤ G).
  const Vec3u home{box.lo[0] / bi[0], box.lo[1] / bi[1], box.lo[2] / bi[2]};
  const Box home_inner = brick_inner_box(dims, bi, home);
  bool single = true;
  for (int a = 0; a < 3; ++a) {
    const std::uint64_t lo = home_inner.lo[a] >= G ? home_inner.lo[a] - G : 0;
    const std::uint64_t hi = std::min(home_inner.hi[a] + G, dims[a]);
    single = single && box.lo[a] >= lo && box.hi[a] <= hi;
  }
  auto copy_from = [&](const DecodedBrick& b, const Box& part) {
    const Box inner = brick_inner_box(dims, bi, b.pos);
    // Voxel v of the level sits at v - inner.lo + G in the stored brick.
    const std::uint64_t run = (part.hi[0] - part.lo[0]) * vb;
    for (std::uint64_t z = part.lo[2]; z < part.hi[2]; ++z) {
      for (std::uint64_t y = part.lo[1]; y < part.hi[1]; ++y) {
        const std::uint64_t sz = z + G - inner.lo[2], sy = y + G - inner.lo[1], sx = part.lo[0] + G - inner.lo[0];
        const std::byte* src = b.data.data() + ((sz * b.dims[1] + sy) * b.dims[0] + sx) * vb;
        std::byte* dst = out + (((z - box.lo[2]) * ext[1] + (y - box.lo[1])) * ext[0] + (part.lo[0] - box.lo[0])) * vb;
        std::memcpy(dst, src, run);
      }
    }
  };
  if (single) {
    BRICKFMT_ASSIGN_OR_RETURN(auto b, cache_->get(k, home));
    copy_from(*b, box);
    return Status::ok();
  }
  for (std::uint64_t bz = box.lo[2] / bi[2]; bz <= (box.hi[2] - 1) / bi[2]; ++bz)
    for (std::uint64_t by = box.lo[1] / bi[1]; by <= (box.hi[1] - 1) / bi[1]; ++by)
      for (std::uint64_t bx = box.lo[0] / bi[0]; bx <= (box.hi[0] - 1) / bi[0]; ++bx) {
        const Vec3u p{bx, by, bz};
        const Box inner = brick_inner_box(dims, bi, p);
        Box part;
        for (int a = 0; a < 3; ++a) {
          part.lo[a] = std::max(box.lo[a], inner.lo[a]);
          part.hi[a] = std::min(box.hi[a], inner.hi[a]);
        }
        BRICKFMT_ASSIGN_OR_RETURN(auto b, cache_->get(k, p));
        copy_from(*b, part);
      }
  return Status::ok();
}

Status RebrickedView::read_brick(std::size_t k, const Vec3u& pos, std::span<std::byte> out, bool with_ghosts) const
    try {
  if (k >= levels_.size()) return invalid_argument("level " + std::to_string(k) + " does not exist");
  const LevelGeometry& lv = levels_[k];
  if (pos[0] >= lv.brick_grid[0] || pos[1] >= lv.brick_grid[1] || pos[2] >= lv.brick_grid[2]) {
    return invalid_argument("small brick position is outside level " + std::to_string(k) + "'s grid");
  }
  if (out.size() != brick_bytes(k, pos, with_ghosts)) return invalid_argument("buffer size does not match the brick");
  const std::size_t vb = reader_->description().volume.voxel_bytes();
  if (!with_ghosts) return gather(k, brick_inner_box(lv.dims, inner_, pos), out.data());
  const Box region = clamped_region(lv.dims, inner_, ghost_, pos);
  const Vec3u rext = region.extent();
  // Interior bricks need no clamping: gather straight into the caller's buffer.
  if (rext == brick_dims(k, pos, true)) return gather(k, region, out.data());
  thread_local std::vector<std::byte> buf;
  buf.resize(region.voxels() * vb);
  BRICKFMT_RETURN_IF_ERROR(gather(k, region, buf.data()));
  // Expand to the stored box, clamping at the volume border.
  const Box in = brick_inner_box(lv.dims, inner_, pos);
  const Vec3u sd = brick_dims(k, pos, true);
  const std::int64_t g = ghost_;
  std::byte* dst = out.data();
  for (std::uint64_t z = 0; z < sd[2]; ++z) {
    const std::uint64_t zz = clamp_to(static_cast<std::int64_t>(in.lo[2] + z) - g, lv.dims[2]) - region.lo[2];
    for (std::uint64_t y = 0; y < sd[1]; ++y) {
      const std::uint64_t yy = clamp_to(static_cast<std::int64_t>(in.lo[1] + y) - g, lv.dims[1]) - region.lo[1];
      const std::byte* row = buf.data() + (zz * rext[1] + yy) * rext[0] * vb;
      // Left ghosts replicate the first voxel, the middle is one copy, right ghosts the last.
      const std::uint64_t left = region.lo[0] + g - in.lo[0];
      for (std::uint64_t x = 0; x < left; ++x, dst += vb) std::memcpy(dst, row, vb);
      std::memcpy(dst, row, rext[0] * vb);
      dst += rext[0] * vb;
      for (std::uint64_t x = left + rext[0]; x < sd[0]; ++x, dst += vb) std::memcpy(dst, row + (rext[0] - 1) * vb, vb);
    }
  }
  return Status::ok();
} catch (...) {
  return detail::status_from_exception("RebrickedView::read_brick");
}

RebrickedRecord RebrickedView::record(std::size_t k, const Vec3u& pos) const {
  RebrickedRecord r;
  const LevelGeometry& lv = level(k);
  detail::check_precondition(pos[0] < lv.brick_grid[0] && pos[1] < lv.brick_grid[1] && pos[2] < lv.brick_grid[2],
                             "RebrickedView::record", "small brick position outside the level's grid");
  if (stats_) {
    const BrickMinMax& m = stats_->levels[k][(pos[2] * lv.brick_grid[1] + pos[1]) * lv.brick_grid[0] + pos[0]];
    r.min = m.min;
    r.max = m.max;
    r.exact = true;
    return r;
  }
  // Union of the stored bricks whose inner boxes cover the small brick's region.
  const FileDescription& d = reader_->description();
  const Vec3u& bi = d.brick_inner;
  const Box box = clamped_region(lv.dims, inner_, ghost_, pos);
  bool first = true;
  detail::dispatch_voxel_type(d.volume.type, [&](auto t) {
    using T = decltype(t);
    for (std::uint64_t bz = box.lo[2] / bi[2]; bz <= (box.hi[2] - 1) / bi[2]; ++bz)
      for (std::uint64_t by = box.lo[1] / bi[1]; by <= (box.hi[1] - 1) / bi[1]; ++by)
        for (std::uint64_t bx = box.lo[0] / bi[0]; bx <= (box.hi[0] - 1) / bi[0]; ++bx) {
          const BrickRecord& s = reader_->brick(k, {bx, by, bz});
          for (std::uint32_t c = 0; c < d.volume.components; ++c) {
            const T lo = s.min[c].as<T>(), hi = s.max[c].as<T>();
            if (first || lo < r.min[c].as<T>() || detail::is_nan(r.min[c].as<T>())) r.min[c] = ScalarBits::of(lo);
            if (first || hi > r.max[c].as<T>() || detail::is_nan(r.max[c].as<T>())) r.max[c] = ScalarBits::of(hi);
          }
          first = false;
        }
  });
  return r;
}

Result<RebrickedRecord> RebrickedView::exact_record(std::size_t k, const Vec3u& pos) const try {
  std::vector<std::byte> b(brick_bytes(k, pos, true));
  BRICKFMT_RETURN_IF_ERROR(read_brick(k, pos, b, true));
  const FileDescription& d = reader_->description();
  RebrickedRecord r;
  r.exact = true;
  detail::dispatch_voxel_type(d.volume.type, [&](auto t) {
    using T = decltype(t);
    const std::uint32_t comps = d.volume.components;
    const T* v = reinterpret_cast<const T*>(b.data());
    const std::size_t n = b.size() / sizeof(T) / comps;
    for (std::uint32_t c = 0; c < comps; ++c) {
      bool seen = false;
      T lo = v[c], hi = v[c];
      for (std::size_t i = 0; i < n; ++i) {
        const T x = v[i * comps + c];
        if (detail::is_nan(x)) continue;
        if (!seen) {
          lo = hi = x;
          seen = true;
          continue;
        }
        if (x < lo) lo = x;
        if (x > hi) hi = x;
      }
      r.min[c] = ScalarBits::of(lo);
      r.max[c] = ScalarBits::of(hi);
    }
  });
  return r;
} catch (...) {
  return detail::status_from_exception("RebrickedView::exact_record");
}

BrickFileSource::BrickFileSource(BrickCache& cache, std::size_t level) : cache_(cache), level_(level) {
  const Reader& r = cache.reader();
  desc_ = r.description().volume;
  const LevelGeometry& lv = r.level(level);
  desc_.dims = lv.dims;
  desc_.spacing = lv.spacing;
  desc_.origin = lv.origin;
}

Status BrickFileSource::read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) try {
  const Reader& r = cache_.reader();
  const std::size_t vb = desc_.voxel_bytes();
  const Vec3u& dims = desc_.dims;
  if (z0 + nz > dims[2] || out.size() != dims[0] * dims[1] * nz * vb) return invalid_argument("slab outside the level");
  const Vec3u& bi = r.description().brick_inner;
  const std::uint64_t G = r.description().ghost;
  const Vec3u& grid = r.level(level_).brick_grid;
  for (std::uint64_t bz = z0 / bi[2]; bz <= (z0 + nz - 1) / bi[2]; ++bz)
    for (std::uint64_t by = 0; by < grid[1]; ++by)
      for (std::uint64_t bx = 0; bx < grid[0]; ++bx) {
        BRICKFMT_ASSIGN_OR_RETURN(auto b, cache_.get(level_, {bx, by, bz}));
        const Box in = brick_inner_box(dims, bi, {bx, by, bz});
        const std::uint64_t za = std::max(in.lo[2], z0), zb = std::min(in.hi[2], z0 + nz);
        const std::uint64_t run = (in.hi[0] - in.lo[0]) * vb;
        for (std::uint64_t z = za; z < zb; ++z)
          for (std::uint64_t y = in.lo[1]; y < in.hi[1]; ++y) {
            const std::byte* src =
                b->data.data() + (((z - in.lo[2] + G) * b->dims[1] + (y - in.lo[1] + G)) * b->dims[0] + G) * vb;
            std::memcpy(out.data() + (((z - z0) * dims[1] + y) * dims[0] + in.lo[0]) * vb, src, run);
          }
      }
  return Status::ok();
} catch (...) {
  return detail::status_from_exception("BrickFileSource::read_slab");
}

}  // namespace brickfmt
