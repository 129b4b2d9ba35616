// Stored and rebricked bricks as float voxels of one component.
#include "brickfmt/brick_source.hpp"

#include <atomic>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "core/api_errors.hpp"
#include "format/scalar_traits.hpp"

namespace brickfmt {
namespace {

// Component `c` of `n` interleaved voxels, rounded to float.
void to_float(VoxelType type, std::uint32_t components, std::uint32_t c, const std::byte* in, std::size_t n,
              float* out) {
  detail::dispatch_voxel_type(type, [&](auto t) {
    using T = decltype(t);
    const std::size_t stride = sizeof(T) * components;
    const std::byte* p = in + sizeof(T) * c;
    for (std::size_t i = 0; i < n; ++i, p += stride) {
      T v;
      std::memcpy(&v, p, sizeof(T));
      out[i] = static_cast<float>(v);
    }
  });
}

// Rounding to float is monotone, so the rounded bounds still bound every rounded voxel.
BrickRange float_range(VoxelType type, const ScalarBits& lo, const ScalarBits& hi) {
  return {static_cast<double>(static_cast<float>(scalar_to_double(type, lo))),
          static_cast<double>(static_cast<float>(scalar_to_double(type, hi)))};
}

Status check_component(const FileDescription& d, std::uint32_t component) {
  if (component >= d.volume.components)
    return invalid_argument("component " + std::to_string(component) + " does not exist (the file has " +
                            std::to_string(d.volume.components) + ")");
  return Status::ok();
}

// Component `component` of a brick that `read` decodes (`bytes` bytes, with ghosts) as
// float into `out`, through a per-thread buffer.
template <class Read>
Status read_component_as_float(const FileDescription& d, std::uint32_t component, std::size_t bytes,
                               std::span<float> out, Read read) {
  BRICKFMT_RETURN_IF_ERROR(check_component(d, component));
  const VolumeDesc& v = d.volume;
  if (out.size() * v.voxel_bytes() != bytes)
    return invalid_argument("read_brick: output size does not match the brick");
  thread_local std::vector<std::byte> buf;
  buf.resize(bytes);
  BRICKFMT_RETURN_IF_ERROR(read(std::span<std::byte>(buf)));
  to_float(v.type, v.components, component, buf.data(), out.size(), out.data());
  return Status::ok();
}

class StoredSource final : public BrickSource {
 public:
  explicit StoredSource(const Reader& r) : r_(r) {}
  const FileDescription& description() const override { return r_.description(); }
  std::size_t level_count() const override { return r_.level_count(); }
  const LevelGeometry& level(std::size_t k) const override { return r_.level(k); }
  const Vec3u& brick_inner() const override { return r_.description().brick_inner; }
  std::uint32_t ghost() const override { return r_.description().ghost; }
  BrickRange range(std::size_t k, const Vec3u& pos, std::uint32_t component) const override {
    const BrickRecord& rec = r_.brick(k, pos);
    detail::check_precondition(component < description().volume.components, "BrickSource::range",
                               "component outside the volume");
    return float_range(r_.description().volume.type, rec.min[component], rec.max[component]);
  }
  Status read_brick(std::size_t k, const Vec3u& pos, std::uint32_t component, std::span<float> out) const override try {
    const std::size_t bytes = r_.brick_bytes(k, pos, true);
    BRICKFMT_RETURN_IF_ERROR(read_component_as_float(
        description(), component, bytes, out, [&](std::span<std::byte> b) { return r_.read_brick(k, pos, b, true); }));
    bricks_.fetch_add(1, std::memory_order_relaxed);
    read_.fetch_add(r_.brick(k, pos).stored_bytes, std::memory_order_relaxed);
    decoded_.fetch_add(bytes, std::memory_order_relaxed);
    return Status::ok();
  } catch (...) {
    return detail::status_from_exception("BrickSource::read_brick");
  }
  SourceCounters counters() const override {
    return {bricks_.load(std::memory_order_relaxed), read_.load(std::memory_order_relaxed),
            decoded_.load(std::memory_order_relaxed)};
  }

 private:
  const Reader& r_;
  mutable std::atomic<std::uint64_t> bricks_{0}, read_{0}, decoded_{0};
};

class RebrickedSource final : public BrickSource {
 public:
  RebrickedSource(const RebrickedView& view, const BrickCache& cache) : view_(view), cache_(cache) {}
  const FileDescription& description() const override { return cache_.reader().description(); }
  std::size_t level_count() const override { return view_.level_count(); }
  const LevelGeometry& level(std::size_t k) const override { return view_.level(k); }
  const Vec3u& brick_inner() const override { return view_.brick_inner(); }
  std::uint32_t ghost() const override { return view_.ghost(); }
  BrickRange range(std::size_t k, const Vec3u& pos, std::uint32_t component) const override {
    const RebrickedRecord rec = view_.record(k, pos);
    detail::check_precondition(component < description().volume.components, "BrickSource::range",
                               "component outside the volume");
    return float_range(description().volume.type, rec.min[component], rec.max[component]);
  }
  Status read_brick(std::size_t k, const Vec3u& pos, std::uint32_t component, std::span<float> out) const override try {
    const std::size_t bytes = view_.brick_bytes(k, pos, true);
    BRICKFMT_RETURN_IF_ERROR(read_component_as_float(description(), component, bytes, out, [&](std::span<std::byte> b) {
      return view_.read_brick(k, pos, b, true);
    }));
    bricks_.fetch_add(1, std::memory_order_relaxed);
    return Status::ok();
  } catch (...) {
    return detail::status_from_exception("BrickSource::read_brick");
  }
  SourceCounters counters() const override {
    const CacheCounters c = cache_.counters();
    return {bricks_.load(std::memory_order_relaxed), c.bytes_read, c.bytes_decoded};
  }

 private:
  const RebrickedView& view_;
  const BrickCache& cache_;
  mutable std::atomic<std::uint64_t> bricks_{0};
};

}  // namespace

std::unique_ptr<BrickSource> make_stored_source(const Reader& reader) { return std::make_unique<StoredSource>(reader); }

std::unique_ptr<BrickSource> make_rebricked_source(const RebrickedView& view, const BrickCache& cache) {
  return std::make_unique<RebrickedSource>(view, cache);
}

Result<std::vector<float>> read_level_as_float(const Reader& reader, std::size_t k, std::uint32_t component,
                                               std::uint64_t max_bytes) try {
  BRICKFMT_RETURN_IF_ERROR(check_component(reader.description(), component));
  if (k >= reader.level_count()) return invalid_argument("level " + std::to_string(k) + " does not exist");
  const LevelGeometry& lv = reader.level(k);
  const std::uint64_t n = product(lv.dims);
  if (n > max_bytes / sizeof(float))
    return out_of_memory("level " + std::to_string(k) + " as float needs " + std::to_string(n * sizeof(float)) +
                         " bytes, more than the " + std::to_string(max_bytes) + " allowed");
  std::vector<float> out(n);
  const VolumeDesc& v = reader.description().volume;
  // One z-slab of brick rows at a time keeps the raw buffer small.
  const std::uint64_t slab = std::max<std::uint64_t>(1, reader.description().brick_inner[2]);
  std::vector<std::byte> buf;
  for (std::uint64_t z = 0; z < lv.dims[2]; z += slab) {
    const std::uint64_t nz = std::min(slab, lv.dims[2] - z);
    const Box box{{0, 0, z}, {lv.dims[0], lv.dims[1], z + nz}};
    buf.resize(box.voxels() * v.voxel_bytes());
    BRICKFMT_RETURN_IF_ERROR(reader.read_box(k, box, buf));
    to_float(v.type, v.components, component, buf.data(), box.voxels(), out.data() + z * lv.dims[0] * lv.dims[1]);
  }
  return out;
} catch (...) {
  return detail::status_from_exception("read_level_as_float");
}

}  // namespace brickfmt
