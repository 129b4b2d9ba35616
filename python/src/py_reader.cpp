#include "py_reader.hpp"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cstring>

#include "brickfmt/box_reader.hpp"
#include "brickfmt/verify.hpp"
#include "py_dtype.hpp"
#include "py_errors.hpp"

namespace py = pybind11;
using brickfmt::Vec3u;

namespace brickpy {

void put_volume_geometry(py::dict& d, const brickfmt::VolumeDesc& v) {
  d["dims"] = py::make_tuple(v.dims[0], v.dims[1], v.dims[2]);
  d["dtype"] = dtype_of(v.type);
  d["components"] = v.components;
  d["spacing"] = py::make_tuple(v.spacing[0], v.spacing[1], v.spacing[2]);
  d["origin"] = py::make_tuple(v.origin[0], v.origin[1], v.origin[2]);
}

py::dict level_dict(const brickfmt::LevelGeometry& lv) {
  py::dict d;
  d["dims"] = py::make_tuple(lv.dims[0], lv.dims[1], lv.dims[2]);
  d["factors"] = py::make_tuple(lv.factors[0], lv.factors[1], lv.factors[2]);
  d["spacing"] = py::make_tuple(lv.spacing[0], lv.spacing[1], lv.spacing[2]);
  d["origin"] = py::make_tuple(lv.origin[0], lv.origin[1], lv.origin[2]);
  d["brick_grid"] = py::make_tuple(lv.brick_grid[0], lv.brick_grid[1], lv.brick_grid[2]);
  return d;
}

void check_box(const Vec3u& dims, const Vec3u& lo, const Vec3u& count, const Vec3u& step) {
  for (int a = 0; a < 3; ++a) {
    if (step[a] == 0) throw py::value_error("a step of 0");
    if (count[a] == 0) continue;
    if (lo[a] >= dims[a] || (count[a] - 1) > (dims[a] - 1 - lo[a]) / step[a]) {
      throw py::index_error("box reaches outside the level (" + std::to_string(dims[a]) + " voxels along " + "xyz"[a] +
                            ")");
    }
  }
}

void check_brick_position(const Vec3u& grid, const Vec3u& pos) {
  for (int a = 0; a < 3; ++a) {
    if (pos[a] >= grid[a]) {
      throw py::index_error("brick position " + std::to_string(pos[a]) + " along " + "xyz"[a] +
                            " is outside the grid of " + std::to_string(grid[a]));
    }
  }
}

namespace {

using brickfmt::Reader;

py::object lossy_dict(const std::optional<brickfmt::LossyInfo>& l) {
  if (!l) return py::none();
  py::dict d;
  d["method"] = brickfmt::lossy_method_name(l->method);
  d["bits"] = l->bits;
  d["nominal_bound"] = l->nominal_bound;
  d["max_abs_error"] = l->max_abs_error;
  d["lossy_bricks"] = l->lossy_bricks;
  d["level_max_abs_error"] = l->level_max_abs_error;
  return d;
}

py::dict description_dict(const PyReader& p) {
  const brickfmt::FileDescription& f = p.reader.description();
  const brickfmt::VolumeDesc& v = f.volume;
  py::dict d;
  d["version"] = py::make_tuple(f.version_major, f.version_minor);
  put_volume_geometry(d, v);
  py::list meta;
  for (const auto& [key, value] : v.metadata)
    meta.append(py::make_tuple(py::bytes(key), py::bytes(value)));  // any bytes: decoded in Python
  d["metadata"] = meta;
  d["brick_inner"] = py::make_tuple(f.brick_inner[0], f.brick_inner[1], f.brick_inner[2]);
  d["ghost"] = f.ghost;
  d["layout"] = brickfmt::layout_name(f.layout);
  d["layout_seed"] = f.layout_seed;
  d["filter"] = brickfmt::downsample_filter_name(f.downsample);
  d["codec"] = brickfmt::to_string(f.codec);
  d["lossy"] = lossy_dict(f.lossy);
  py::list levels;
  for (std::size_t k = 0; k < p.reader.level_count(); ++k) levels.append(level_dict(p.reader.level(k)));
  d["levels"] = levels;
  py::list sub;
  for (const brickfmt::SubBrickStats& s : p.reader.sub_brick_stats())
    sub.append(py::make_tuple(py::make_tuple(s.inner[0], s.inner[1], s.inner[2]), s.ghost));
  d["sub_brick_stats"] = sub;
  d["file_bytes"] = p.reader.file_bytes();
  return d;
}

void check_level(const Reader& r, std::size_t k) {
  if (k >= r.level_count()) {
    throw py::index_error("level " + std::to_string(k) + " does not exist (the file has " +
                          std::to_string(r.level_count()) + ")");
  }
}

py::array read_box(const PyReader& p, std::size_t k, const Vec3u& lo, const Vec3u& count, const Vec3u& step,
                   unsigned threads) {
  check_level(p.reader, k);
  check_box(p.reader.level(k).dims, lo, count, step);
  const brickfmt::VolumeDesc& v = p.reader.description().volume;
  py::array out = new_volume_array(v.type, v.components, count);
  std::span<std::byte> bytes(static_cast<std::byte*>(out.mutable_data()), static_cast<std::size_t>(out.nbytes()));
  brickfmt::Status s;
  {
    py::gil_scoped_release nogil;
    s = brickfmt::read_strided_box(p.reader, k, brickfmt::StridedBox{lo, count, step}, bytes, {threads});
  }
  check(s);
  return out;
}

py::array read_brick(const PyReader& p, std::size_t k, const Vec3u& pos, bool ghosts) {
  check_level(p.reader, k);
  check_brick_position(p.reader.level(k).brick_grid, pos);
  const brickfmt::VolumeDesc& v = p.reader.description().volume;
  py::array out = new_volume_array(v.type, v.components, p.reader.brick_dims(k, pos, ghosts));
  std::span<std::byte> bytes(static_cast<std::byte*>(out.mutable_data()), static_cast<std::size_t>(out.nbytes()));
  brickfmt::Status s;
  {
    py::gil_scoped_release nogil;
    s = p.reader.read_brick(k, pos, bytes, ghosts);
  }
  check(s);
  return out;
}

// The records of level k as columns (scanline order of the brick grid, x fastest).
py::dict brick_columns(const PyReader& p, std::size_t k) {
  check_level(p.reader, k);
  const auto recs = p.reader.bricks(k);
  const brickfmt::VolumeDesc& v = p.reader.description().volume;
  const auto n = static_cast<py::ssize_t>(recs.size());
  const auto comps = static_cast<py::ssize_t>(v.components);
  py::array_t<std::uint64_t> offset(n), stored(n), checksum(n);
  py::array_t<std::uint8_t> codec(n), filters(n), flags(n);
  py::array_t<std::int8_t> level(n);
  py::array mins(dtype_of(v.type), std::vector<py::ssize_t>{n, comps});
  py::array maxs(dtype_of(v.type), std::vector<py::ssize_t>{n, comps});
  const std::size_t scalar = brickfmt::voxel_type_size(v.type);
  auto* mn = static_cast<std::byte*>(mins.mutable_data());
  auto* mx = static_cast<std::byte*>(maxs.mutable_data());
  for (py::ssize_t i = 0; i < n; ++i) {
    const brickfmt::BrickRecord& r = recs[static_cast<std::size_t>(i)];
    offset.mutable_at(i) = r.offset;
    stored.mutable_at(i) = r.stored_bytes;
    checksum.mutable_at(i) = r.checksum;
    codec.mutable_at(i) = static_cast<std::uint8_t>(r.codec);
    level.mutable_at(i) = r.codec_level;
    filters.mutable_at(i) = r.filters;
    flags.mutable_at(i) = r.flags;
    for (py::ssize_t c = 0; c < comps; ++c) {
      std::memcpy(mn + (i * comps + c) * scalar, r.min[c].bytes.data(), scalar);
      std::memcpy(mx + (i * comps + c) * scalar, r.max[c].bytes.data(), scalar);
    }
  }
  py::dict d;
  d["offset"] = offset;
  d["stored_bytes"] = stored;
  d["checksum"] = checksum;
  d["codec"] = codec;
  d["codec_level"] = level;
  d["filters"] = filters;
  d["flags"] = flags;
  d["min"] = mins;
  d["max"] = maxs;
  return d;
}

py::dict histogram(const PyReader& p, std::size_t k, std::uint32_t component) {
  check_level(p.reader, k);
  const brickfmt::VolumeDesc& v = p.reader.description().volume;
  if (component >= v.components) {
    throw py::index_error("component " + std::to_string(component) + " does not exist (the file has " +
                          std::to_string(v.components) + ")");
  }
  const brickfmt::LevelHistogram& h = p.reader.histogram(k, component);
  const auto n = static_cast<py::ssize_t>(h.counts.size());
  py::array_t<std::uint64_t> counts(n);
  py::array lo(dtype_of(v.type), std::vector<py::ssize_t>{n});
  py::array hi(dtype_of(v.type), std::vector<py::ssize_t>{n});
  const std::size_t scalar = brickfmt::voxel_type_size(v.type);
  for (py::ssize_t i = 0; i < n; ++i) {
    counts.mutable_at(i) = h.counts[static_cast<std::size_t>(i)];
    brickfmt::ScalarBits a, b;
    brickfmt::histogram_bin_range(v.type, h.first_bin + static_cast<std::uint32_t>(i), &a, &b);
    std::memcpy(static_cast<std::byte*>(lo.mutable_data()) + i * scalar, a.bytes.data(), scalar);
    std::memcpy(static_cast<std::byte*>(hi.mutable_data()) + i * scalar, b.bytes.data(), scalar);
  }
  py::dict d;
  d["first_bin"] = h.first_bin;
  d["bin_count"] = brickfmt::histogram_bin_count(v.type);
  d["counts"] = counts;
  d["lo"] = lo;
  d["hi"] = hi;
  d["nan_count"] = h.nan_count;
  return d;
}

// Decodes every brick of every level (checksums included), in parallel.
py::dict verify(const PyReader& p, unsigned threads) {
  brickfmt::VerifyReport v;
  {
    py::gil_scoped_release nogil;
    v = brickfmt::verify_bricks(p.reader, threads);
  }
  py::dict d;
  d["bricks"] = v.bricks;
  d["checked_bytes"] = v.checked_bytes;
  d["problems"] = v.problems;
  return d;
}

}  // namespace

void register_reader(py::module_& m) {
  py::class_<PyReader, std::shared_ptr<PyReader>>(m, "_Reader")
      .def_static(
          "open",
          [](const std::string& path) {
            brickfmt::Result<Reader> r = brickfmt::internal_error("not opened");
            {
              py::gil_scoped_release nogil;
              r = Reader::open(path);
            }
            return std::make_shared<PyReader>(PyReader{take(std::move(r)), path});
          },
          py::arg("path"))
      .def_readonly("path", &PyReader::path)
      .def("description", &description_dict)
      .def("read_box", &read_box, py::arg("level"), py::arg("lo"), py::arg("count"), py::arg("step"),
           py::arg("threads") = 0)
      .def("read_brick", &read_brick, py::arg("level"), py::arg("pos"), py::arg("ghosts"))
      .def("brick_columns", &brick_columns, py::arg("level"))
      .def("histogram", &histogram, py::arg("level"), py::arg("component"))
      .def("verify", &verify, py::arg("threads") = 0);
}

}  // namespace brickpy
