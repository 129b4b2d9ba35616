// The Reader and the rebricked view as Python classes (_Reader, _RebrickedView):
// plain values in the library's (x, y, z) order and numpy arrays in C order
// (z, y, x[, c]); the pure-Python package (python/brickfmt/) builds the public
// objects, numpy indexing and the (z, y, x) order on top.
#pragma once

#include <pybind11/pybind11.h>

#include <memory>
#include <string>

#include "brickfmt/reader.hpp"

namespace brickpy {

struct PyReader {
  brickfmt::Reader reader;
  std::string path;
};

void register_reader(pybind11::module_& m);
void register_rebricked_view(pybind11::module_& m);

// The level as a dict: dims, factors, spacing, origin, brick_grid (each x, y, z).
pybind11::dict level_dict(const brickfmt::LevelGeometry& lv);
// dims, dtype, components, spacing and origin (x, y, z order) into `d`.
void put_volume_geometry(pybind11::dict& d, const brickfmt::VolumeDesc& v);
// Raises IndexError unless `lo + i × step` (i < count) lies inside `dims` on every axis, or a step is 0.
void check_box(const brickfmt::Vec3u& dims, const brickfmt::Vec3u& lo, const brickfmt::Vec3u& count,
               const brickfmt::Vec3u& step);
// Raises IndexError unless `pos` is inside the brick grid.
void check_brick_position(const brickfmt::Vec3u& grid, const brickfmt::Vec3u& pos);

}  // namespace brickpy
