// The format's voxel types as numpy dtypes (native byte order: the library's
// voxels are little-endian, and so is every host it builds on — checked below).
#pragma once

#include <pybind11/numpy.h>

#include <optional>
#include <vector>

#include "brickfmt/types.hpp"

namespace brickpy {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "brickfmt's Python module assumes a little-endian host");

pybind11::dtype dtype_of(brickfmt::VoxelType t);
// The voxel type of a numpy dtype of any byte order (sets *swapped for a
// non-native one), or nullopt for dtypes the format lacks (bool, float16, complex, ...).
std::optional<brickfmt::VoxelType> voxel_type_of(const pybind11::dtype& d, bool* swapped);

// A new C-order array of shape (z, y, x) or (z, y, x, c) for `count` (x, y, z) voxels.
pybind11::array new_volume_array(brickfmt::VoxelType t, std::uint32_t components, const brickfmt::Vec3u& count);

}  // namespace brickpy
