// netCDF files for the importer tests, written with NetCDF-C itself.
//
//   write_netcdf_zyx(dir.file("t.nc"), NC_NETCDF4, NC_FLOAT, values, {nz, ny, nx});
#pragma once

#include <gtest/gtest.h>
#include <netcdf.h>

#include <array>
#include <cstddef>
#include <string>
#include <vector>

// A NetCDF-C call that must succeed (in a function returning void).
#define NC_OK(expr) ASSERT_EQ((expr), NC_NOERR) << #expr << ": " << nc_strerror(expr)

namespace brickfmt_test {

// A file with one variable v(z, y, x) of type T; `zyx` its extents, z first.
template <class T>
void write_netcdf_zyx(const std::string& path, int cmode, nc_type type, const std::vector<T>& values,
                      std::array<std::size_t, 3> zyx) {
  int nc, dz, dy, dx, v;
  NC_OK(nc_create(path.c_str(), cmode | NC_CLOBBER, &nc));
  NC_OK(nc_def_dim(nc, "z", zyx[0], &dz));
  NC_OK(nc_def_dim(nc, "y", zyx[1], &dy));
  NC_OK(nc_def_dim(nc, "x", zyx[2], &dx));
  const int dims[3] = {dz, dy, dx};
  NC_OK(nc_def_var(nc, "v", type, 3, dims, &v));
  NC_OK(nc_enddef(nc));
  NC_OK(nc_put_var(nc, v, values.data()));
  NC_OK(nc_close(nc));
}

}  // namespace brickfmt_test
