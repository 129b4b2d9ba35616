#include "brickfmt/box_reader.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <limits>
#include <mutex>
#include <new>
#include <stdexcept>
#include <vector>

#include "codec/codec.hpp"

namespace brickfmt {
namespace {

// A decoded brick as the box copy sees it: level voxel v (inside the brick's
// stored box and the level) is voxel ((v.z − o.z)·d.y + (v.y − o.y))·d.x + (v.x − o.x)
// of `data`. A constant brick is one voxel (`constant`), with no decode behind it.
// With `shuffle_elem` > 1, `data` is still byte-shuffled by that scalar size (the
// rows the box needs are unshuffled straight into it: one pass less per brick).
struct BrickPixels {
  std::span<const std::byte> data;
  Vec3u dims{0, 0, 0};
  Vec3i origin{0, 0, 0};
  bool constant = false;
  std::size_t shuffle_elem = 0;
};

// Along one axis: brick `brick` holds the output indices [i0, i1).
struct AxisSegment {
  std::uint64_t brick, i0, i1;
};

// The bricks one axis of the box touches, in increasing order. Costs O(touched
// bricks), whatever the step: a step longer than a brick jumps over bricks.
std::vector<AxisSegment> axis_segments(std::uint64_t lo, std::uint64_t count, std::uint64_t step, std::uint64_t inner) {
  std::vector<AxisSegment> segs;
  for (std::uint64_t i = 0; i < count;) {
    const std::uint64_t b = (lo + i * step) / inner;
    const std::uint64_t next = std::min(count, ceil_div((b + 1) * inner - lo, step));
    segs.push_back({b, i, next});
    i = next;
  }
  return segs;
}

// A brick whose stored box (inner box ± ghost, within the level) holds every
// voxel of [first, last] along one axis, if there is one.
bool single_brick(std::uint64_t first, std::uint64_t last, std::uint64_t inner, std::uint64_t ghost,
                  std::uint64_t extent, std::uint64_t* brick) {
  for (const std::uint64_t b : {first / inner, last / inner}) {
    const std::uint64_t lo = b * inner >= ghost ? b * inner - ghost : 0;
    const std::uint64_t hi = std::min((b + 1) * inner + ghost, extent);
    if (first >= lo && last < hi) {
      *brick = b;
      return true;
    }
  }
  return false;
}

// Copies `n` voxels of `VB` bytes, `stride` voxels apart in the source.
template <std::size_t VB>
void gather_voxels(std::byte* dst, const std::byte* src, std::uint64_t n, std::uint64_t stride) {
  for (std::uint64_t i = 0; i < n; ++i) std::memcpy(dst + i * VB, src + i * stride * VB, VB);
}
template <std::size_t VB>
void fill_voxels(std::byte* dst, const std::byte* voxel, std::uint64_t n) {
  for (std::uint64_t i = 0; i < n; ++i) std::memcpy(dst + i * VB, voxel, VB);
}

using GatherFn = void (*)(std::byte*, const std::byte*, std::uint64_t, std::uint64_t);
using FillFn = void (*)(std::byte*, const std::byte*, std::uint64_t);

// Fixed-size copies for the voxel sizes that exist (1..8 bytes × 1..4 components).
template <class Fn, template <std::size_t> class Op>
Fn pick(std::size_t vb) {
  switch (vb) {
    case 1:
      return &Op<1>::run;
    case 2:
      return &Op<2>::run;
    case 3:
      return &Op<3>::run;
    case 4:
      return &Op<4>::run;
    case 6:
      return &Op<6>::run;
    case 8:
      return &Op<8>::run;
    case 12:
      return &Op<12>::run;
    case 16:
      return &Op<16>::run;
    case 24:
      return &Op<24>::run;
    case 32:
      return &Op<32>::run;
    default:
      return nullptr;
  }
}
template <std::size_t VB>
struct GatherOp {
  static void run(std::byte* d, const std::byte* s, std::uint64_t n, std::uint64_t stride) {
    gather_voxels<VB>(d, s, n, stride);
  }
};
template <std::size_t VB>
struct FillOp {
  static void run(std::byte* d, const std::byte* v, std::uint64_t n) { fill_voxels<VB>(d, v, n); }
};

// The stored bricks of a file.
class StoredBricks {
 public:
  explicit StoredBricks(const Reader& r) : r_(r) {}
  const LevelGeometry* level(std::size_t k) const { return k < r_.level_count() ? &r_.level(k) : nullptr; }
  const Vec3u& inner() const { return r_.description().brick_inner; }
  std::uint64_t ghost() const { return r_.description().ghost; }
  std::size_t voxel_bytes() const { return r_.description().volume.voxel_bytes(); }
  // Lossy bricks decode their ghosts with their own error: every voxel then comes
  // from the brick that owns it, so a voxel reads the same through any box.
  bool ghosts_equal_neighbours() const { return !r_.description().lossy.has_value(); }

  Status fetch(std::size_t k, const Vec3u& pos, std::vector<std::byte>& scratch, BrickPixels* px) const {
    const BrickRecord& rec = r_.brick(k, pos);
    const VolumeDesc& v = r_.description().volume;
    const Box inner = brick_inner_box(r_.level(k).dims, this->inner(), pos);
    for (int a = 0; a < 3; ++a) px->origin[a] = static_cast<std::int64_t>(inner.lo[a]) - std::int64_t(ghost());
    px->dims = r_.brick_dims(k, pos, true);
    px->constant = rec.is_constant();
    px->shuffle_elem = 0;
    if (px->constant) {
      const std::size_t scalar = voxel_type_size(v.type);
      scratch.resize(v.voxel_bytes());
      for (std::uint32_t c = 0; c < v.components; ++c)
        std::memcpy(scratch.data() + c * scalar, rec.min[c].bytes.data(), scalar);
      px->data = scratch;
      return Status::ok();
    }
    scratch.resize(r_.brick_bytes(k, pos, true));
    px->data = scratch;
    if (rec.codec == CodecId::kZfp || (rec.filters & ~kFilterShuffle) != 0) {
      return r_.read_brick(k, pos, scratch, true);  // lossy transforms: the reader decodes them
    }
    // A lossless codec, maybe shuffled: decompress here and leave the unshuffle to the copy.
    thread_local std::vector<std::byte> stored;
    BRICKFMT_RETURN_IF_ERROR(r_.read_stored_bytes(k, pos, &stored));  // checks the checksum
    if (Status s = detail::decompress(rec.codec, stored, scratch); !s) {
      return s.with_context("level " + std::to_string(k) + " brick (" + std::to_string(pos[0]) + "," +
                            std::to_string(pos[1]) + "," + std::to_string(pos[2]) + ") at offset " +
                            std::to_string(rec.offset) + ": ");
    }
    if (rec.filters & kFilterShuffle) px->shuffle_elem = voxel_type_size(v.type);
    return Status::ok();
  }

 private:
  const Reader& r_;
};

// The small bricks of a rebricked view.
class ViewBricks {
 public:
  explicit ViewBricks(const RebrickedView& v) : v_(v) {
    if (v.level_count() > 0) {
      const Vec3u d = v.brick_dims(0, {0, 0, 0}, false);
      vb_ = v.brick_bytes(0, {0, 0, 0}, false) / product(d);
    }
  }
  const LevelGeometry* level(std::size_t k) const { return k < v_.level_count() ? &v_.level(k) : nullptr; }
  const Vec3u& inner() const { return v_.brick_inner(); }
  std::uint64_t ghost() const { return v_.ghost(); }
  std::size_t voxel_bytes() const { return vb_; }
  // Small bricks are assembled by copying from stored ones: reading each without its
  // ghosts costs least, so every voxel comes from the small brick that owns it.
  bool ghosts_equal_neighbours() const { return false; }

  Status fetch(std::size_t k, const Vec3u& pos, std::vector<std::byte>& scratch, BrickPixels* px) const {
    const Box inner = brick_inner_box(v_.level(k).dims, this->inner(), pos);
    for (int a = 0; a < 3; ++a) px->origin[a] = static_cast<std::int64_t>(inner.lo[a]);
    px->dims = inner.extent();
    scratch.resize(v_.brick_bytes(k, pos, false));
    BRICKFMT_RETURN_IF_ERROR(v_.read_brick(k, pos, scratch, false));
    px->data = scratch;
    return Status::ok();
  }

 private:
  const RebrickedView& v_;
  std::size_t vb_ = 0;
};

template <class Bricks>
Status read_box_from(const Bricks& src, std::size_t k, const StridedBox& box, std::span<std::byte> out,
                     const BoxReadOptions& options) {
  const LevelGeometry* lv = src.level(k);
  if (!lv) return invalid_argument("level " + std::to_string(k) + " does not exist");
  const std::size_t vb = src.voxel_bytes();
  const char* axis = "xyz";
  for (int a = 0; a < 3; ++a) {
    if (box.step[a] == 0) return invalid_argument(std::string("step along ") + axis[a] + " is 0");
    if (box.count[a] == 0) continue;
    const std::uint64_t span = box.count[a] - 1;
    if (box.lo[a] >= lv->dims[a] || span > (lv->dims[a] - 1 - box.lo[a]) / box.step[a]) {
      return invalid_argument(std::string("box reaches outside level ") + std::to_string(k) + " along " + axis[a] +
                              " (first voxel " + std::to_string(box.lo[a]) + ", " + std::to_string(box.count[a]) +
                              " voxels " + std::to_string(box.step[a]) + " apart; the level has " +
                              std::to_string(lv->dims[a]) + ")");
    }
  }
  if (box.voxels() > std::numeric_limits<std::size_t>::max() / vb || out.size() != box.voxels() * vb) {
    return invalid_argument("buffer of " + std::to_string(out.size()) + " bytes for a box of " +
                            std::to_string(box.voxels()) + " voxels of " + std::to_string(vb) + " bytes");
  }
  if (box.voxels() == 0) return Status::ok();

  const Vec3u& bi = src.inner();
  std::array<std::vector<AxisSegment>, 3> segs;
  Vec3u one{0, 0, 0};
  bool single = src.ghosts_equal_neighbours();
  for (int a = 0; a < 3 && single; ++a) {
    const std::uint64_t last = box.lo[a] + (box.count[a] - 1) * box.step[a];
    single = single_brick(box.lo[a], last, bi[a], src.ghost(), lv->dims[a], &one[a]);
  }
  for (int a = 0; a < 3; ++a) {
    segs[a] = single ? std::vector<AxisSegment>{{one[a], 0, box.count[a]}}
                     : axis_segments(box.lo[a], box.count[a], box.step[a], bi[a]);
  }

  const GatherFn gather = pick<GatherFn, GatherOp>(vb);
  const FillFn fill = pick<FillFn, FillOp>(vb);
  if (!gather || !fill) return internal_error("no copy for voxels of " + std::to_string(vb) + " bytes");
  const Vec3u& c = box.count;
  const std::size_t nx = segs[0].size(), ny = segs[1].size(), tasks = nx * ny * segs[2].size();

  std::mutex error_mutex;
  std::atomic<std::size_t> first_error{tasks};
  Status error;
  auto run = [&](std::size_t t) {
    if (t > first_error.load(std::memory_order_relaxed)) return;  // an earlier brick failed: the result is its error
    const AxisSegment& sx = segs[0][t % nx];
    const AxisSegment& sy = segs[1][(t / nx) % ny];
    const AxisSegment& sz = segs[2][t / (nx * ny)];
    thread_local std::vector<std::byte> scratch;
    BrickPixels px;
    if (Status s = src.fetch(k, {sx.brick, sy.brick, sz.brick}, scratch, &px); !s) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (t < first_error.load()) {
        first_error.store(t);
        error = std::move(s);
      }
      return;
    }
    const std::uint64_t run_x = sx.i1 - sx.i0;
    const std::int64_t x0 = static_cast<std::int64_t>(box.lo[0] + sx.i0 * box.step[0]) - px.origin[0];
    const std::int64_t y0 = static_cast<std::int64_t>(box.lo[1] + sy.i0 * box.step[1]) - px.origin[1];
    const std::size_t elem = px.shuffle_elem;
    const std::size_t per_voxel = elem > 1 ? vb / elem : 0;  // scalars per voxel (shuffled data)
    const std::uint64_t row_voxels = px.dims[0];
    for (std::uint64_t iz = sz.i0; iz < sz.i1; ++iz) {
      const std::int64_t z = static_cast<std::int64_t>(box.lo[2] + iz * box.step[2]) - px.origin[2];
      std::byte* plane = out.data() + ((iz * c[1] + sy.i0) * c[0] + sx.i0) * vb;
      const std::uint64_t first = (std::uint64_t(z) * px.dims[1] + std::uint64_t(y0)) * row_voxels + std::uint64_t(x0);
      const std::uint64_t rows = sy.i1 - sy.i0;
      if (elem > 1 && box.step[0] == 1) {  // the plane's rows in one call
        detail::unshuffle_rows(px.data.data(), px.data.size() / elem, elem, first * per_voxel, run_x * per_voxel, rows,
                               box.step[1] * row_voxels * per_voxel, plane, c[0] * vb);
        continue;
      }
      for (std::uint64_t r = 0; r < rows; ++r) {
        std::byte* dst = plane + r * c[0] * vb;
        const std::uint64_t v = first + r * box.step[1] * row_voxels;
        if (px.constant) {
          fill(dst, px.data.data(), run_x);
        } else if (elem > 1) {  // every step-th voxel: its scalars are a run each
          detail::unshuffle_rows(px.data.data(), px.data.size() / elem, elem, v * per_voxel, per_voxel, run_x,
                                 box.step[0] * per_voxel, dst, vb);
        } else if (box.step[0] == 1) {
          std::memcpy(dst, px.data.data() + v * vb, run_x * vb);
        } else {
          gather(dst, px.data.data() + v * vb, run_x, box.step[0]);
        }
      }
    }
  };

  if (tasks == 1 || options.threads == 1) {
    for (std::size_t t = 0; t < tasks && first_error.load() == tasks; ++t) run(t);
  } else {
    auto all = [&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tasks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t t = r.begin(); t != r.end(); ++t) run(t);
      });
    };
    if (options.threads == 0) {
      all();
    } else {
      tbb::task_arena arena(static_cast<int>(options.threads));
      arena.execute(all);
    }
  }
  if (first_error.load() != tasks) return error;
  return Status::ok();
}

// Errors are values: an allocation that fails in any task (TBB hands it to the
// caller) or a codec library's exception becomes a Status.
template <class Bricks>
Status read_box_guarded(const Bricks& src, std::size_t k, const StridedBox& box, std::span<std::byte> out,
                        const BoxReadOptions& options) {
  try {
    return read_box_from(src, k, box, out, options);
  } catch (const std::bad_alloc&) {
    return out_of_memory("reading a box of level " + std::to_string(k) + ": out of memory for a decoded brick");
  } catch (const std::exception& e) {
    return internal_error(std::string("reading a box of level ") + std::to_string(k) + ": " + e.what());
  }
}

}  // namespace

Status read_strided_box(const Reader& reader, std::size_t k, const StridedBox& box, std::span<std::byte> out,
                        const BoxReadOptions& options) {
  return read_box_guarded(StoredBricks(reader), k, box, out, options);
}

Status read_strided_box(const RebrickedView& view, std::size_t k, const StridedBox& box, std::span<std::byte> out,
                        const BoxReadOptions& options) {
  return read_box_guarded(ViewBricks(view), k, box, out, options);
}

}  // namespace brickfmt
