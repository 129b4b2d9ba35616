// Geometry of a netCDF variable from the 1-D coordinate variables of its
// dimensions: a uniform axis gives spacing and origin; a non-uniform one is
// stored with its mean step, its values recorded under
// netcdf.coordinates.<axis>, and a warning.
//
//   apply_coordinates(var.group, {dimid_x, dimid_y, dimid_z}, desc, warnings, where);
#pragma once

#include <array>
#include <string>
#include <vector>

#include "brickfmt/types.hpp"

namespace brickconv::detail {

// Sets desc.origin, desc.spacing and the metadata origin_source, direction,
// netcdf.coordinate_units, spatial_units and netcdf.coordinates.<axis> from
// the coordinate variables of the dimensions of x, y and z (desc.dims are
// their lengths); a problem with a coordinate variable is a warning.
void apply_coordinates(int group, const std::array<int, 3>& dimids, brickfmt::VolumeDesc& desc,
                       std::vector<std::string>& warnings, const std::string& where);

}  // namespace brickconv::detail
