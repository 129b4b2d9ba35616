#include "builder/cascade.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <bit>
#include <cstring>
#include <limits>
#include <mutex>

#include "builder/downsample_filters.hpp"
#include "builder/float_mean.hpp"
#include "builder/plane_ring.hpp"
#include "builder/sub_brick_stats.hpp"
#include "builder/wide_sum.hpp"
#include "core/tsan_handoff.hpp"
#include "format/scalar_traits.hpp"

namespace brickfmt::detail {
namespace {

// First error raised inside a parallel loop; later ones are dropped.
class ErrorSlot {
 public:
  void set(Status s) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (status_.is_ok()) status_ = std::move(s);
    failed_ = true;
  }
  bool failed() const { return failed_; }
  Status take() { return std::move(status_); }

 private:
  std::mutex mutex_;
  Status status_;
  std::atomic<bool> failed_{false};
};

template <class T>
class Cascade {
  static constexpr bool kFloat = std::is_floating_point_v<T>;
  // A footprint sum: exact integers (wide_sum.hpp), or the float slots of float_mean.hpp.
  using Sum = typename std::conditional_t<kFloat, FloatSlotOf<T>, WideOf<T>>::type;
  using Pool = std::conditional_t<kFloat, SumPool<T>, char>;  // floats: a row's exact sums

  // Mean filter: the next level's plane of footprint sums, being accumulated.
  struct Pending {
    std::vector<Sum> sums;    // [y][x][component]
    std::vector<Pool> pools;  // floats: one per row
  };

  struct Level {
    LevelGeometry geom;
    PlaneRing ring;
    std::uint64_t next_row = 0;
    std::array<bool, 3> halve_to_next{false, false, false};
    Pending pending;
    std::vector<std::uint64_t> histogram;  // [component][bin]
    std::vector<std::uint64_t> nan_counts;
    std::vector<SubBrickAccumulator<T>> sub_bricks;  // one per plan.sub_bricks
  };

 public:
  Cascade(SlabSource& source, const BuildPlan& plan, BrickStager& stager, const BuildProgressCallback& progress)
      : source_(source),
        plan_(plan),
        stager_(stager),
        progress_(progress),
        comps_(plan.desc.volume.components),
        bins_(histogram_bin_count(plan.desc.volume.type)) {
    const auto& levels = plan.desc.levels;
    levels_.resize(levels.size());
    for (std::size_t k = 0; k < levels.size(); ++k) {
      Level& L = levels_[k];
      L.geom = levels[k];
      const std::size_t plane_voxels = L.geom.dims[0] * L.geom.dims[1];
      L.ring = PlaneRing(ring_capacity(L.geom.dims, plan.desc.brick_inner, plan.desc.ghost),
                         plane_voxels * comps_ * sizeof(T));
      L.histogram.assign(std::size_t{comps_} * bins_, 0);
      L.nan_counts.assign(comps_, 0);
      if (k + 1 < levels.size()) {
        for (int a = 0; a < 3; ++a) L.halve_to_next[a] = levels[k + 1].factors[a] != levels[k].factors[a];
        if (plan.desc.downsample == DownsampleFilter::kMean) {
          L.pending.sums.resize(levels[k + 1].dims[0] * levels[k + 1].dims[1] * comps_);
          if constexpr (kFloat) L.pending.pools.resize(levels[k + 1].dims[1]);
        }
      }
    }
    result_.records.resize(plan.record_count);
    if (plan.encode.lossy()) result_.losses.resize(plan.record_count);
    for (const SubBrickShape& s : plan.sub_bricks) {
      SubBrickStats t;
      t.inner = s.inner;
      t.ghost = s.ghost;
      for (const LevelGeometry& lv : levels) t.levels.emplace_back(product(brick_grid_for(lv.dims, s.inner)));
      result_.sub_brick_stats.push_back(std::move(t));
    }
    for (std::size_t k = 0; k < levels_.size(); ++k) {
      for (std::size_t i = 0; i < plan.sub_bricks.size(); ++i) {
        levels_[k].sub_bricks.emplace_back(levels_[k].geom.dims, plan.sub_bricks[i], comps_,
                                           &result_.sub_brick_stats[i].levels[k]);
      }
    }
  }

  Result<CascadeResult> run() {
    const Vec3u dims = plan_.desc.volume.dims;
    const std::uint64_t plane_bytes = levels_[0].ring.plane_bytes();
    BuildProgress p;
    p.slices_total = dims[2];
    p.input_bytes_total = plane_bytes * dims[2];
    for (std::uint64_t z = 0; z < dims[2]; ++z) {
      std::byte* plane = levels_[0].ring.plane(z);
      BRICKFMT_RETURN_IF_ERROR(source_.read_slab(z, 1, std::span<std::byte>(plane, plane_bytes))
                                   .with_context("reading slice " + std::to_string(z) + ": "));
      BRICKFMT_RETURN_IF_ERROR(push_plane(0, z, nullptr));
      p.slices_done = z + 1;
      p.input_bytes_done = plane_bytes * (z + 1);
      p.stored_bytes = stored_bytes_;
      if (progress_ && !progress_(p)) return cancelled("cancelled at slice " + std::to_string(z + 1));
    }
    finish_histograms();
    return std::move(result_);
  }

 private:
  // Plane z of level k is in levels_[k].ring; `wide` holds its footprint sums
  // (mean filter, k ≥ 1), else null.
  Status push_plane(std::size_t k, std::uint64_t z, const Pending* wide) {
    BRICKFMT_RETURN_IF_ERROR(cut_ready_rows(k, z));
    for (auto& acc : levels_[k].sub_bricks) acc.add_plane(reinterpret_cast<const T*>(levels_[k].ring.plane(z)), z);
    if (k + 1 < levels_.size()) return downsample(k, z, wide);
    return Status::ok();
  }

  std::uint64_t row_last_plane(const Level& L, std::uint64_t row) const {
    const std::uint64_t bz = plan_.desc.brick_inner[2];
    const std::uint64_t nz = L.geom.dims[2];
    const std::uint64_t end = std::min((row + 1) * bz, nz) - 1 + plan_.desc.ghost;
    return std::min(end, nz - 1);
  }

  Status cut_ready_rows(std::size_t k, std::uint64_t z) {
    Level& L = levels_[k];
    while (L.next_row < L.geom.brick_grid[2] && row_last_plane(L, L.next_row) <= z) {
      BRICKFMT_RETURN_IF_ERROR(cut_row(k, L.next_row));
      ++L.next_row;
    }
    return Status::ok();
  }

  Status cut_row(std::size_t k, std::uint64_t row) {
    Level& L = levels_[k];
    const Vec3u grid = L.geom.brick_grid;
    const std::uint64_t row_bricks = grid[0] * grid[1];
    const std::uint64_t first = plan_.level_first_record[k] + row * row_bricks;
    ErrorSlot error;
    tbb::parallel_for(tbb::blocked_range<std::uint64_t>(0, row_bricks, 1), [&](const auto& r) {
      EncodeScratch& scratch = local_scratch();
      tsan_acquire(&scratch);  // the last merge zeroed it (tsan_handoff.hpp)
      struct Release {
        EncodeScratch* s;
        ~Release() { tsan_release(s); }
      } release{&scratch};
      for (std::uint64_t i = r.begin(); i != r.end() && !error.failed(); ++i) {
        const Vec3u pos{i % grid[0], i / grid[0], row};
        BrickRecord& rec = result_.records[first + i];
        BrickLoss loss;
        auto bytes = encode_brick(plan_.encode, L.ring, L.geom.dims, pos, scratch, &rec, &loss);
        if (!result_.losses.empty()) result_.losses[first + i] = loss;
        if (!bytes) {
          error.set(bytes.status().with_context("level " + std::to_string(k) + " brick (" + std::to_string(pos[0]) +
                                                "," + std::to_string(pos[1]) + "," + std::to_string(pos[2]) + "): "));
          return;
        }
        if (!bytes->empty()) {
          if (Status s = stager_.put(first + i, *bytes); !s) {
            error.set(std::move(s));
            return;
          }
        }
      }
    });
    if (error.failed()) return error.take();
    for (EncodeScratch& s : scratch_) merge_histogram(L, s);
    for (std::uint64_t i = 0; i < row_bricks; ++i) stored_bytes_ += result_.records[first + i].stored_bytes;
    return Status::ok();
  }

  EncodeScratch& local_scratch() {
    EncodeScratch& s = scratch_.local();
    if (s.histogram.empty()) {
      s.histogram.assign(std::size_t{comps_} * bins_, 0);
      s.nan_counts.assign(comps_, 0);
      s.touched.assign(comps_, {bins_, 0});
      s.hist32.assign(std::size_t{2} * comps_ * bins_, 0);
    }
    return s;
  }

  void merge_histogram(Level& L, EncodeScratch& s) {
    tsan_acquire(&s);  // what the row's tasks wrote (tsan_handoff.hpp)
    if (s.histogram.empty()) return;
    for (std::uint32_t c = 0; c < comps_; ++c) {
      auto& [lo, hi] = s.touched[c];
      std::uint64_t* src = s.histogram.data() + std::size_t{c} * bins_;
      std::uint64_t* dst = L.histogram.data() + std::size_t{c} * bins_;
      for (std::uint32_t b = lo; b <= hi && b < bins_; ++b) {
        dst[b] += src[b];
        src[b] = 0;
      }
      lo = bins_;
      hi = 0;
      L.nan_counts[c] += s.nan_counts[c];
      s.nan_counts[c] = 0;
    }
    tsan_release(&s);
  }

  Status downsample(std::size_t k, std::uint64_t z, const Pending* wide) {
    Level& L = levels_[k];
    Level& N = levels_[k + 1];
    const bool hz = L.halve_to_next[2];
    const bool complete = !hz || (z % 2 == 1) || z + 1 == L.geom.dims[2];
    const std::uint64_t zn = hz ? z / 2 : z;
    if (plan_.desc.downsample == DownsampleFilter::kMean) {
      accumulate_sums(L, N, z, wide, /*first=*/!hz || z % 2 == 0);
      if (!complete) return Status::ok();
      round_means(N, zn, L.pending);
      return push_plane(k + 1, zn, &L.pending);
    }
    if (!complete) return Status::ok();
    reduce_plane(L, N, z, hz && z % 2 == 1);
    return push_plane(k + 1, zn, nullptr);
  }

  // pending (next level's plane) = or += the x/y reduction of plane z.
  void accumulate_sums(Level& L, Level& N, std::uint64_t z, const Pending* wide, bool first) {
    const T* vals = reinterpret_cast<const T*>(L.ring.plane(z));
    if constexpr (kFloat) {
      if (wide)
        accumulate_float_sums(L, N, wide->sums.data(), &wide->pools, first);
      else
        accumulate_float_sums(L, N, vals, nullptr, first);
    } else if (wide) {
      const Sum* sums = wide->sums.data();
      accumulate_sums_from(
          L, N, [sums](std::size_t i) { return sums[i]; }, first);
    } else {
      accumulate_sums_from(
          L, N, [vals](std::size_t i) { return static_cast<Sum>(vals[i]); }, first);
    }
  }

  // Floats: rows of level-0 values (In = T) or of the finer level's sums (In = Sum), through
  // the exactness-checked fast path and the exact fallback of float_mean.hpp.
  template <class In>
  void accumulate_float_sums(Level& L, Level& N, const In* in, const std::vector<Pool>* in_pools, bool first) {
    const std::uint64_t nx = L.geom.dims[0], ny = L.geom.dims[1];
    const std::uint64_t mx = N.geom.dims[0], my = N.geom.dims[1];
    const bool hx = L.halve_to_next[0], hy = L.halve_to_next[1];
    const std::uint32_t comps = comps_;
    tbb::parallel_for(tbb::blocked_range<std::uint64_t>(0, my, 8), [&](const auto& r) {
      std::vector<double> err(mx * comps);  // scratch: which sums of a row were not exact
      for (std::uint64_t yo = r.begin(); yo != r.end(); ++yo) {
        const std::uint64_t y0 = hy ? 2 * yo : yo;
        const std::uint64_t y1 = (hy && y0 + 1 < ny) ? y0 + 1 : y0;
        const MeanRowInput<In, T> row0{in + y0 * nx * comps, in_pools ? &(*in_pools)[y0] : nullptr};
        const MeanRowInput<In, T> row1{in + y1 * nx * comps, in_pools ? &(*in_pools)[y1] : nullptr};
        FloatMeanRows<T>::accumulate(row0, row1, y1 != y0, nx, mx, hx, comps, L.pending.sums.data() + yo * mx * comps,
                                     L.pending.pools[yo], first, err.data());
      }
    });
  }

  template <class Load>
  void accumulate_sums_from(Level& L, Level& N, Load load, bool first) {
    const std::uint64_t nx = L.geom.dims[0], ny = L.geom.dims[1];
    const std::uint64_t mx = N.geom.dims[0], my = N.geom.dims[1];
    const bool hx = L.halve_to_next[0], hy = L.halve_to_next[1];
    const std::uint32_t comps = comps_;
    Sum* pending = L.pending.sums.data();
    tbb::parallel_for(tbb::blocked_range<std::uint64_t>(0, my, 8), [&](const auto& r) {
      for (std::uint64_t yo = r.begin(); yo != r.end(); ++yo) {
        const std::uint64_t y0 = hy ? 2 * yo : yo;
        const std::uint64_t yn = (hy && y0 + 1 < ny) ? 2 : 1;
        const std::size_t row0 = y0 * nx * comps, row1 = (y0 + yn - 1) * nx * comps;
        Sum* out = pending + yo * mx * comps;
        std::uint64_t xo = 0;
        if (hx && comps == 1 && yn == 2) {
          // The common interior case, summed in the same order as the general loop below:
          // ((v(x0,y0) + v(x1,y0)) + v(x0,y1)) + v(x1,y1).
          for (; 2 * xo + 1 < nx; ++xo) {
            const std::size_t i = 2 * xo;
            const Sum acc = ((load(row0 + i) + load(row0 + i + 1)) + load(row1 + i)) + load(row1 + i + 1);
            out[xo] = first ? acc : out[xo] + acc;
          }
        }
        for (; xo < mx; ++xo) {
          const std::uint64_t x0 = hx ? 2 * xo : xo;
          const std::uint64_t xn = (hx && x0 + 1 < nx) ? 2 : 1;
          for (std::uint32_t c = 0; c < comps; ++c) {
            Sum acc{};
            bool have = false;
            for (std::uint64_t dy = 0; dy < yn; ++dy) {
              const std::size_t row = dy ? row1 : row0;
              for (std::uint64_t dx = 0; dx < xn; ++dx) {
                const Sum v = load(row + (x0 + dx) * comps + c);
                acc = have ? acc + v : v;
                have = true;
              }
            }
            Sum& o = out[xo * comps + c];
            o = first ? acc : o + acc;
          }
        }
      }
    });
  }

  void round_means(Level& N, std::uint64_t zn, const Pending& pending) {
    const Vec3u& n0 = plan_.desc.volume.dims;
    const Vec3u& f = N.geom.factors;
    const std::uint64_t mx = N.geom.dims[0], my = N.geom.dims[1];
    const std::uint64_t cz = footprint_extent(zn, f[2], n0[2]);
    T* out = reinterpret_cast<T*>(N.ring.plane(zn));
    const std::uint32_t comps = comps_;
    const Sum* sums = pending.sums.data();
    tbb::parallel_for(tbb::blocked_range<std::uint64_t>(0, my, 8), [&](const auto& r) {
      for (std::uint64_t y = r.begin(); y != r.end(); ++y) {
        const std::uint64_t cyz = cz * footprint_extent(y, f[1], n0[1]);
        if constexpr (kFloat) {
          const std::size_t row = y * mx * comps;
          FloatMeanRows<T>::round(sums + row, pending.pools[y], out + row, mx, comps, cyz, f[0], n0[0]);
        } else {
          for (std::uint64_t x = 0; x < mx; ++x) {
            const std::uint64_t count = cyz * footprint_extent(x, f[0], n0[0]);
            const std::size_t i = (y * mx + x) * comps;
            if ((count & (count - 1)) == 0) {  // not std::has_single_bit: that calls libgcc's popcount here
              const int shift = std::countr_zero(count);
              for (std::uint32_t c = 0; c < comps; ++c) out[i + c] = round_mean_pow2<T>(sums[i + c], shift);
            } else {
              for (std::uint32_t c = 0; c < comps; ++c) out[i + c] = round_mean<T>(sums[i + c], count);
            }
          }
        }
      }
    });
  }

  // The non-mean filters: children from plane z (and z-1 when z is halved),
  // both still in the window.
  void reduce_plane(Level& L, Level& N, std::uint64_t z, bool two_planes) {
    const std::uint64_t nx = L.geom.dims[0], ny = L.geom.dims[1];
    const std::uint64_t mx = N.geom.dims[0], my = N.geom.dims[1];
    const bool hx = L.halve_to_next[0], hy = L.halve_to_next[1];
    const T* planes[2] = {reinterpret_cast<const T*>(L.ring.plane(two_planes ? z - 1 : z)),
                          reinterpret_cast<const T*>(L.ring.plane(z))};
    const int np = two_planes ? 2 : 1;
    const std::uint64_t zn = L.halve_to_next[2] ? z / 2 : z;
    T* out = reinterpret_cast<T*>(N.ring.plane(zn));
    const std::uint32_t comps = comps_;
    const DownsampleFilter filter = plan_.desc.downsample;
    tbb::parallel_for(tbb::blocked_range<std::uint64_t>(0, my, 8), [&](const auto& r) {
      T children[8];
      for (std::uint64_t yo = r.begin(); yo != r.end(); ++yo) {
        const std::uint64_t y0 = hy ? 2 * yo : yo;
        const std::uint64_t yn = (hy && y0 + 1 < ny) ? 2 : 1;
        for (std::uint64_t xo = 0; xo < mx; ++xo) {
          const std::uint64_t x0 = hx ? 2 * xo : xo;
          const std::uint64_t xn = (hx && x0 + 1 < nx) ? 2 : 1;
          for (std::uint32_t c = 0; c < comps; ++c) {
            int n = 0;
            for (int p = 0; p < np; ++p)
              for (std::uint64_t dy = 0; dy < yn; ++dy)
                for (std::uint64_t dx = 0; dx < xn; ++dx)
                  children[n++] = planes[p][((y0 + dy) * nx + x0 + dx) * comps + c];
            out[(yo * mx + xo) * comps + c] = reduce_children<T>(filter, children, n);
          }
        }
      }
    });
  }

  void finish_histograms() {
    result_.histograms.resize(levels_.size());
    for (std::size_t k = 0; k < levels_.size(); ++k) {
      Level& L = levels_[k];
      for (EncodeScratch& s : scratch_) merge_histogram(L, s);
      result_.histograms[k].resize(comps_);
      for (std::uint32_t c = 0; c < comps_; ++c) {
        const std::uint64_t* h = L.histogram.data() + std::size_t{c} * bins_;
        std::uint32_t lo = 0, hi = bins_;
        while (lo < hi && h[lo] == 0) ++lo;
        while (hi > lo && h[hi - 1] == 0) --hi;
        LevelHistogram& out = result_.histograms[k][c];
        out.first_bin = lo;
        out.counts.assign(h + lo, h + hi);
        out.nan_count = L.nan_counts[c];
      }
      std::vector<std::uint64_t>().swap(L.histogram);
    }
  }

  SlabSource& source_;
  const BuildPlan& plan_;
  BrickStager& stager_;
  const BuildProgressCallback& progress_;
  std::uint32_t comps_;
  std::uint32_t bins_;
  std::vector<Level> levels_;
  tbb::enumerable_thread_specific<EncodeScratch> scratch_;
  CascadeResult result_;
  std::uint64_t stored_bytes_ = 0;
};

}  // namespace

Result<CascadeResult> run_cascade(SlabSource& source, const BuildPlan& plan, BrickStager& stager,
                                  const BuildProgressCallback& progress) {
  return dispatch_voxel_type(plan.desc.volume.type, [&](auto t) -> Result<CascadeResult> {
    Cascade<decltype(t)> cascade(source, plan, stager, progress);
    return cascade.run();
  });
}

}  // namespace brickfmt::detail
