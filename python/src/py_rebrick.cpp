#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cstring>
#include <optional>

#include "brickfmt/box_reader.hpp"
#include "brickfmt/brick_cache.hpp"
#include "brickfmt/rebrick.hpp"
#include "py_dtype.hpp"
#include "py_errors.hpp"
#include "py_reader.hpp"

namespace py = pybind11;
using brickfmt::Vec3u;

namespace brickpy {
namespace {

// A rebricked view with its own cache over an open file (kept alive by the view).
struct PyView {
  std::shared_ptr<PyReader> owner;
  std::unique_ptr<brickfmt::BrickCache> cache;
  std::optional<brickfmt::RebrickedView> view;

  const brickfmt::VolumeDesc& volume() const { return owner->reader.description().volume; }
  void check_level(std::size_t k) const {
    if (k >= view->level_count()) throw py::index_error("level " + std::to_string(k) + " does not exist");
  }
};

std::shared_ptr<PyView> create(std::shared_ptr<PyReader> reader, const Vec3u& inner, std::uint32_t ghost,
                               std::uint64_t cache_bytes, const std::string& policy) {
  brickfmt::CachePolicy p;
  if (policy == "lru") {
    p = brickfmt::CachePolicy::kLru;
  } else if (policy == "frame-aware") {
    p = brickfmt::CachePolicy::kFrameAware;
  } else {
    throw StatusError(brickfmt::invalid_argument("cache policy must be 'lru' or 'frame-aware', got '" + policy + "'"));
  }
  auto v = std::make_shared<PyView>();
  v->owner = std::move(reader);
  v->cache = std::make_unique<brickfmt::BrickCache>(v->owner->reader, cache_bytes, p);
  v->view.emplace(take(brickfmt::RebrickedView::create(*v->cache, inner, ghost)));
  return v;
}

py::array read_box(const PyView& v, std::size_t k, const Vec3u& lo, const Vec3u& count, const Vec3u& step,
                   unsigned threads) {
  v.check_level(k);
  check_box(v.view->level(k).dims, lo, count, step);
  py::array out = new_volume_array(v.volume().type, v.volume().components, count);
  std::span<std::byte> bytes(static_cast<std::byte*>(out.mutable_data()), static_cast<std::size_t>(out.nbytes()));
  brickfmt::Status s;
  {
    py::gil_scoped_release nogil;
    s = brickfmt::read_strided_box(*v.view, k, brickfmt::StridedBox{lo, count, step}, bytes, {threads});
  }
  check(s);
  return out;
}

py::array read_brick(const PyView& v, std::size_t k, const Vec3u& pos, bool ghosts) {
  v.check_level(k);
  check_brick_position(v.view->level(k).brick_grid, pos);
  py::array out = new_volume_array(v.volume().type, v.volume().components, v.view->brick_dims(k, pos, ghosts));
  std::span<std::byte> bytes(static_cast<std::byte*>(out.mutable_data()), static_cast<std::size_t>(out.nbytes()));
  brickfmt::Status s;
  {
    py::gil_scoped_release nogil;
    s = v.view->read_brick(k, pos, bytes, ghosts);
  }
  check(s);
  return out;
}

py::tuple record_tuple(const PyView& v, const brickfmt::RebrickedRecord& r) {
  const brickfmt::VolumeDesc& vol = v.volume();
  const auto comps = static_cast<py::ssize_t>(vol.components);
  py::array mn(dtype_of(vol.type), std::vector<py::ssize_t>{comps});
  py::array mx(dtype_of(vol.type), std::vector<py::ssize_t>{comps});
  const std::size_t scalar = brickfmt::voxel_type_size(vol.type);
  for (py::ssize_t c = 0; c < comps; ++c) {
    std::memcpy(static_cast<std::byte*>(mn.mutable_data()) + c * scalar, r.min[c].bytes.data(), scalar);
    std::memcpy(static_cast<std::byte*>(mx.mutable_data()) + c * scalar, r.max[c].bytes.data(), scalar);
  }
  return py::make_tuple(mn, mx, r.exact);
}

py::dict counters(const PyView& v) {
  const brickfmt::CacheCounters c = v.cache->counters();
  py::dict d;
  d["hits"] = c.hits;
  d["misses"] = c.misses;
  d["bytes_read"] = c.bytes_read;
  d["bytes_decoded"] = c.bytes_decoded;
  d["evictions"] = c.evictions;
  d["resident_bytes"] = v.cache->resident_bytes();
  d["resident_bricks"] = v.cache->resident_bricks();
  return d;
}

}  // namespace

void register_rebricked_view(py::module_& m) {
  py::class_<PyView, std::shared_ptr<PyView>>(m, "_RebrickedView")
      .def(py::init(&create), py::arg("reader"), py::arg("inner"), py::arg("ghost"), py::arg("cache_bytes"),
           py::arg("policy"))
      .def("level",
           [](const PyView& v, std::size_t k) {
             v.check_level(k);
             return level_dict(v.view->level(k));
           })
      .def("read_box", &read_box, py::arg("level"), py::arg("lo"), py::arg("count"), py::arg("step"),
           py::arg("threads") = 0)
      .def("read_brick", &read_brick, py::arg("level"), py::arg("pos"), py::arg("ghosts"))
      .def("record",
           [](const PyView& v, std::size_t k, const Vec3u& pos) {
             v.check_level(k);
             check_brick_position(v.view->level(k).brick_grid, pos);
             return record_tuple(v, v.view->record(k, pos));
           })
      .def("exact_record",
           [](const PyView& v, std::size_t k, const Vec3u& pos) {
             v.check_level(k);
             check_brick_position(v.view->level(k).brick_grid, pos);
             brickfmt::Result<brickfmt::RebrickedRecord> r = brickfmt::internal_error("not read");
             {
               py::gil_scoped_release nogil;
               r = v.view->exact_record(k, pos);
             }
             return record_tuple(v, take(std::move(r)));
           })
      .def("counters", &counters)
      .def("end_frame", [](PyView& v) { v.cache->end_frame(); });
}

}  // namespace brickpy
