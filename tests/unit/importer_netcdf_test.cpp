// The netCDF importer: files written here with NetCDF-C in every on-disk
// format (classic, 64-bit offset, CDF-5, netCDF-4, netCDF-4 classic model),
// every numeric type, both dimension orders (C order and a variable declared
// (x, y, z)), 4-D variables cut with --time, uniform and non-uniform
// coordinates, fill values and packing (recorded, or applied with --rescale),
// groups, and the errors; truncated and garbled files; and files made by
// ncgen from CDL text, compared value for value with what ncdump prints.
#include <gtest/gtest.h>
#include <netcdf.h>

#include <cmath>
#include <filesystem>

#include "fixtures_util.hpp"
#include "importers/importers.hpp"
#include "netcdf_fixtures.hpp"
#include "sci_fixtures.hpp"

namespace {

using brickfmt::ErrorCode;
using brickfmt::VoxelType;
using namespace brickfmt_test;

constexpr std::size_t kNx = 7, kNy = 5, kNz = 4;

brickconv::OpenResult open_nc(const std::string& path, brickconv::ImportOptions o = {}) {
  return brickconv::open_netcdf(brickconv::disk_files(), path, o);
}

// Writes a file with one 3-D variable v(z, y, x) of type T.
template <class T>
void write_zyx(const std::string& path, int cmode, nc_type type, const std::vector<T>& values) {
  write_netcdf_zyx(path, cmode, type, values, {kNz, kNy, kNx});
}

struct FormatCase {
  int cmode;
  const char* name;
  const char* byte_order;
};

TEST(ImporterNetcdf, EveryOnDiskFormat) {
  TempDir dir;
  const std::vector<FormatCase> cases{{NC_CLASSIC_MODEL, "classic", "big"},
                                      {NC_64BIT_OFFSET, "64-bit offset", "big"},
                                      {NC_64BIT_DATA, "cdf5", "big"},
                                      {NC_NETCDF4, "netCDF-4", "little"},
                                      {NC_NETCDF4 | NC_CLASSIC_MODEL, "netCDF-4 classic model", "little"}};
  const auto values = test_values<std::int16_t>(kNx * kNy * kNz);
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.file(std::string("f") + std::to_string(c.cmode) + ".nc");
    write_zyx(path, c.cmode == NC_CLASSIC_MODEL ? 0 : c.cmode, NC_SHORT, values);
    auto in = open_nc(path);
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    const auto& d = (*in)->describe();
    EXPECT_EQ(d.dims, (brickfmt::Vec3u{kNx, kNy, kNz}));
    EXPECT_EQ(d.type, VoxelType::kI16);
    EXPECT_EQ(meta(d, "source_format"), "netcdf");
    EXPECT_EQ(meta(d, "netcdf.format"), c.name);
    EXPECT_EQ(meta(d, "netcdf.variable"), "v");
    EXPECT_EQ(meta(d, "original_byte_order"), c.byte_order);
    EXPECT_EQ((*in)->format_name(), "netcdf");
    expect_volume([&] { return open_nc(path); }, native_bytes(values));
  }
}

template <class T>
void check_type(const std::string& path, nc_type t, VoxelType expected) {
  SCOPED_TRACE(std::string("nc_type ") + std::to_string(t));
  const auto values = test_values<T>(kNx * kNy * kNz, static_cast<unsigned>(t));
  write_zyx(path, NC_NETCDF4, t, values);
  auto in = open_nc(path);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().type, expected);
  expect_volume([&] { return open_nc(path); }, native_bytes(values));
}

TEST(ImporterNetcdf, EveryNumericType) {
  TempDir dir;
  check_type<std::int8_t>(dir.file("b.nc"), NC_BYTE, VoxelType::kI8);
  check_type<std::uint8_t>(dir.file("ub.nc"), NC_UBYTE, VoxelType::kU8);
  check_type<std::int16_t>(dir.file("s.nc"), NC_SHORT, VoxelType::kI16);
  check_type<std::uint16_t>(dir.file("us.nc"), NC_USHORT, VoxelType::kU16);
  check_type<std::int32_t>(dir.file("i.nc"), NC_INT, VoxelType::kI32);
  check_type<std::uint32_t>(dir.file("ui.nc"), NC_UINT, VoxelType::kU32);
  check_type<std::int64_t>(dir.file("l.nc"), NC_INT64, VoxelType::kI64);
  check_type<std::uint64_t>(dir.file("ul.nc"), NC_UINT64, VoxelType::kU64);
  check_type<float>(dir.file("f.nc"), NC_FLOAT, VoxelType::kF32);
  check_type<double>(dir.file("d.nc"), NC_DOUBLE, VoxelType::kF64);
}

TEST(ImporterNetcdf, UnsignedAttributeOnClassicBytes) {
  TempDir dir;
  const std::string path = dir.file("u.nc");
  const auto values = test_values<std::uint8_t>(kNx * kNy * kNz);
  int nc, dz, dy, dx, v;
  NC_OK(nc_create(path.c_str(), NC_CLOBBER, &nc));
  NC_OK(nc_def_dim(nc, "z", kNz, &dz));
  NC_OK(nc_def_dim(nc, "y", kNy, &dy));
  NC_OK(nc_def_dim(nc, "x", kNx, &dx));
  const int dims[3] = {dz, dy, dx};
  NC_OK(nc_def_var(nc, "v", NC_BYTE, 3, dims, &v));
  NC_OK(nc_put_att_text(nc, v, "_Unsigned", 4, "true"));
  NC_OK(nc_enddef(nc));
  NC_OK(nc_put_var(nc, v, values.data()));
  NC_OK(nc_close(nc));
  auto in = open_nc(path);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().type, VoxelType::kU8);
  expect_volume([&] { return open_nc(path); }, native_bytes(values));
}

// A variable declared (x, y, z): z varies fastest in the file.
void write_xyz(const std::string& path, int cmode, const std::vector<float>& file_order, bool chunked,
               const char* nx = "x", const char* ny = "y", const char* nz = "z") {
  int nc, dz, dy, dx, v;
  NC_OK(nc_create(path.c_str(), cmode | NC_CLOBBER, &nc));
  NC_OK(nc_def_dim(nc, nx, kNx, &dx));
  NC_OK(nc_def_dim(nc, ny, kNy, &dy));
  NC_OK(nc_def_dim(nc, nz, kNz, &dz));
  const int dims[3] = {dx, dy, dz};
  NC_OK(nc_def_var(nc, "v", NC_FLOAT, 3, dims, &v));
  if (chunked) {
    const std::size_t chunks[3] = {3, 2, 3};
    NC_OK(nc_def_var_chunking(nc, v, NC_CHUNKED, chunks));
    NC_OK(nc_def_var_deflate(nc, v, 1, 1, 4));
  }
  NC_OK(nc_enddef(nc));
  NC_OK(nc_put_var_float(nc, v, file_order.data()));
  NC_OK(nc_close(nc));
}

std::vector<float> xyz_to_xfastest(const std::vector<float>& file_order) {
  std::vector<float> out(file_order.size());
  for (std::size_t x = 0; x < kNx; ++x)
    for (std::size_t y = 0; y < kNy; ++y)
      for (std::size_t z = 0; z < kNz; ++z) out[x + kNx * (y + kNy * z)] = file_order[(x * kNy + y) * kNz + z];
  return out;
}

TEST(ImporterNetcdf, VariableDeclaredXYZIsTransposed) {
  TempDir dir;
  const auto file_order = test_values<float>(kNx * kNy * kNz);
  const auto expected = native_bytes(xyz_to_xfastest(file_order));
  for (int cmode : {0, NC_64BIT_OFFSET, NC_NETCDF4}) {
    for (bool chunked : {false, true}) {
      if (chunked && cmode != NC_NETCDF4) continue;
      SCOPED_TRACE("cmode " + std::to_string(cmode) + (chunked ? " chunked" : ""));
      const std::string path = dir.file("xyz" + std::to_string(cmode) + (chunked ? "c" : "") + ".nc");
      write_xyz(path, cmode, file_order, chunked);
      auto in = open_nc(path);
      ASSERT_TRUE(in.is_ok()) << in.status().message();
      EXPECT_EQ((*in)->describe().dims, (brickfmt::Vec3u{kNx, kNy, kNz}));
      EXPECT_NE(meta((*in)->describe(), "netcdf.axes").find("x=x y=y z=z"), std::string::npos);
      expect_volume([&] { return open_nc(path); }, expected);
      if (chunked) {
        EXPECT_EQ(meta((*in)->describe(), "netcdf.chunking"), "3 2 3");
      }
    }
  }
}

TEST(ImporterNetcdf, AxesFromCoordinateAttributes) {
  // Dimension names that say nothing, declared (i, j, k) = (x, y, z); the
  // coordinates' axis attributes say which is which. (Coordinates are defined
  // with the data: NetCDF-C 4.9 damages a netCDF-4 file when coordinate
  // variables are added to it after reopening.)
  TempDir dir;
  const std::string path = dir.file("axis.nc");
  const auto file_order = test_values<float>(kNx * kNy * kNz);
  int nc, d[3], v, ids[3];
  const char* names[3] = {"i", "j", "k"};
  const char* axes[3] = {"X", "Y", "Z"};
  const std::size_t lens[3] = {kNx, kNy, kNz};
  NC_OK(nc_create(path.c_str(), NC_NETCDF4 | NC_CLOBBER, &nc));
  for (int a = 0; a < 3; ++a) NC_OK(nc_def_dim(nc, names[a], lens[a], &d[a]));
  NC_OK(nc_def_var(nc, "v", NC_FLOAT, 3, d, &v));
  for (int a = 0; a < 3; ++a) {
    NC_OK(nc_def_var(nc, names[a], NC_DOUBLE, 1, &d[a], &ids[a]));
    NC_OK(nc_put_att_text(nc, ids[a], "axis", 1, axes[a]));
  }
  NC_OK(nc_enddef(nc));
  NC_OK(nc_put_var_float(nc, v, file_order.data()));
  for (int a = 0; a < 3; ++a) {
    std::vector<double> c(lens[a]);
    for (std::size_t i = 0; i < c.size(); ++i) c[i] = static_cast<double>(i) * (a + 1);
    NC_OK(nc_put_var_double(nc, ids[a], c.data()));
  }
  NC_OK(nc_close(nc));
  auto in = open_nc(path);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  EXPECT_EQ((*in)->describe().spacing, (brickfmt::Vec3d{1, 2, 3}));
  EXPECT_NE(meta((*in)->describe(), "netcdf.axes").find("x=i y=j z=k"), std::string::npos);
  expect_volume([&] { return open_nc(path); }, native_bytes(xyz_to_xfastest(file_order)));
}

// temp(time, z, y, x) with an unlimited time axis and a time coordinate.
void write_4d(const std::string& path, int cmode, const std::vector<float>& values, std::size_t steps) {
  int nc, dt, dz, dy, dx, v, tv;
  NC_OK(nc_create(path.c_str(), cmode | NC_CLOBBER, &nc));
  NC_OK(nc_def_dim(nc, "time", NC_UNLIMITED, &dt));
  NC_OK(nc_def_dim(nc, "z", kNz, &dz));
  NC_OK(nc_def_dim(nc, "y", kNy, &dy));
  NC_OK(nc_def_dim(nc, "x", kNx, &dx));
  const int dims[4] = {dt, dz, dy, dx};
  NC_OK(nc_def_var(nc, "temp", NC_FLOAT, 4, dims, &v));
  NC_OK(nc_def_var(nc, "time", NC_DOUBLE, 1, &dt, &tv));
  NC_OK(nc_put_att_text(nc, tv, "units", 26, "hours since 2000-01-01 0:0"));
  NC_OK(nc_enddef(nc));
  const std::size_t start[4] = {0, 0, 0, 0}, count[4] = {steps, kNz, kNy, kNx};
  NC_OK(nc_put_vara_float(nc, v, start, count, values.data()));
  std::vector<double> t(steps);
  for (std::size_t i = 0; i < steps; ++i) t[i] = 6.0 * static_cast<double>(i);
  const std::size_t ts[1] = {0}, tc[1] = {steps};
  NC_OK(nc_put_vara_double(nc, tv, ts, tc, t.data()));
  NC_OK(nc_close(nc));
}

TEST(ImporterNetcdf, FourDimensionalVariableNeedsTime) {
  TempDir dir;
  const std::size_t steps = 3, n = kNx * kNy * kNz;
  const auto values = test_values<float>(n * steps);
  for (int cmode : {0, NC_NETCDF4}) {
    SCOPED_TRACE(cmode);
    const std::string path = dir.file("t" + std::to_string(cmode) + ".nc");
    write_4d(path, cmode, values, steps);
    auto no_time = open_nc(path);
    ASSERT_FALSE(no_time.is_ok());
    EXPECT_EQ(no_time.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(no_time.status().message().find("3 time steps"), std::string::npos) << no_time.status().message();
    EXPECT_NE(no_time.status().message().find("--time"), std::string::npos);
    EXPECT_NE(no_time.status().message().find(path), std::string::npos);
    for (std::uint64_t t = 0; t < steps; ++t) {
      brickconv::ImportOptions o;
      o.time_index = t;
      auto in = open_nc(path, o);
      ASSERT_TRUE(in.is_ok()) << in.status().message();
      EXPECT_EQ((*in)->describe().dims, (brickfmt::Vec3u{kNx, kNy, kNz}));
      EXPECT_EQ(meta((*in)->describe(), "netcdf.time_index"), std::to_string(t));
      EXPECT_EQ(meta((*in)->describe(), "netcdf.time_value"), std::to_string(6 * t));
      std::vector<float> step(values.begin() + static_cast<std::ptrdiff_t>(t * n),
                              values.begin() + static_cast<std::ptrdiff_t>((t + 1) * n));
      expect_volume([&] { return open_nc(path, o); }, native_bytes(step));
    }
    brickconv::ImportOptions past;
    past.time_index = steps;
    auto bad = open_nc(path, past);
    ASSERT_FALSE(bad.is_ok());
    EXPECT_NE(bad.status().message().find("--time 3"), std::string::npos) << bad.status().message();
  }
  // --time on a 3-D variable is a mistake, said as such.
  const std::string flat = dir.file("flat.nc");
  write_zyx(flat, 0, NC_FLOAT, test_values<float>(n));
  brickconv::ImportOptions o;
  o.time_index = 0;
  auto r = open_nc(flat, o);
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("no time dimension"), std::string::npos) << r.status().message();
}

// v(z, y, x) with coordinate variables z, y, x holding the given values.
void write_with_coordinates(const std::string& path, const std::vector<double>& cx, const std::vector<double>& cy,
                            const std::vector<double>& cz, const std::vector<float>& values, const char* units) {
  int nc, dz, dy, dx, v, vx, vy, vz;
  NC_OK(nc_create(path.c_str(), NC_CLOBBER, &nc));
  NC_OK(nc_def_dim(nc, "z", cz.size(), &dz));
  NC_OK(nc_def_dim(nc, "y", cy.size(), &dy));
  NC_OK(nc_def_dim(nc, "x", cx.size(), &dx));
  NC_OK(nc_def_var(nc, "z", NC_DOUBLE, 1, &dz, &vz));
  NC_OK(nc_def_var(nc, "y", NC_FLOAT, 1, &dy, &vy));
  NC_OK(nc_def_var(nc, "x", NC_DOUBLE, 1, &dx, &vx));
  for (int id : {vx, vy, vz}) NC_OK(nc_put_att_text(nc, id, "units", std::strlen(units), units));
  const int dims[3] = {dz, dy, dx};
  NC_OK(nc_def_var(nc, "v", NC_FLOAT, 3, dims, &v));
  NC_OK(nc_enddef(nc));
  NC_OK(nc_put_var_double(nc, vz, cz.data()));
  std::vector<float> fy(cy.begin(), cy.end());
  NC_OK(nc_put_var_float(nc, vy, fy.data()));
  NC_OK(nc_put_var_double(nc, vx, cx.data()));
  NC_OK(nc_put_var_float(nc, v, values.data()));
  NC_OK(nc_close(nc));
}

std::vector<double> arith(std::size_t n, double first, double step) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = first + step * static_cast<double>(i);
  return v;
}

TEST(ImporterNetcdf, UniformCoordinatesGiveSpacingAndOrigin) {
  TempDir dir;
  const std::string path = dir.file("uni.nc");
  const auto values = test_values<float>(kNx * kNy * kNz);
  write_with_coordinates(path, arith(kNx, 10, 0.5), arith(kNy, -3, 0.1), arith(kNz, 100, -4), values, "mm");
  auto in = open_nc(path);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const auto& d = (*in)->describe();
  EXPECT_DOUBLE_EQ(d.spacing[0], 0.5);
  EXPECT_NEAR(d.spacing[1], 0.1, 1e-6);  // float32 coordinates
  EXPECT_DOUBLE_EQ(d.spacing[2], 4);
  EXPECT_DOUBLE_EQ(d.origin[0], 10);
  EXPECT_DOUBLE_EQ(d.origin[1], -3);
  EXPECT_DOUBLE_EQ(d.origin[2], 100);
  EXPECT_EQ(meta(d, "direction"), "1 0 0 0 1 0 0 0 -1");  // z descends
  EXPECT_EQ(meta(d, "spatial_units"), "mm");
  EXPECT_TRUE((*in)->warnings().empty());
  expect_volume([&] { return open_nc(path); }, native_bytes(values));
}

TEST(ImporterNetcdf, NonUniformAxisIsRecordedAndWarned) {
  TempDir dir;
  const std::string path = dir.file("nonuni.nc");
  const auto values = test_values<float>(kNx * kNy * kNz);
  write_with_coordinates(path, arith(kNx, 0, 1), arith(kNy, 0, 1), {0, 1, 3, 9}, values, "m");
  auto in = open_nc(path);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  const auto& d = (*in)->describe();
  EXPECT_EQ(meta(d, "netcdf.coordinates.z"), "0 1 3 9");
  EXPECT_DOUBLE_EQ(d.spacing[2], 3);  // the mean step
  ASSERT_EQ((*in)->warnings().size(), 1u);
  EXPECT_NE((*in)->warnings()[0].find("not uniform"), std::string::npos) << (*in)->warnings()[0];
  EXPECT_NE((*in)->warnings()[0].find("axis Z"), std::string::npos) << (*in)->warnings()[0];
  EXPECT_NE((*in)->warnings()[0].find(path), std::string::npos);
}

// packed(z, y, x) short with _FillValue, missing_value, scale_factor and add_offset.
void write_packed(const std::string& path, const std::vector<std::int16_t>& values, bool double_attrs) {
  int nc, dz, dy, dx, v;
  NC_OK(nc_create(path.c_str(), NC_NETCDF4 | NC_CLOBBER, &nc));
  NC_OK(nc_def_dim(nc, "z", kNz, &dz));
  NC_OK(nc_def_dim(nc, "y", kNy, &dy));
  NC_OK(nc_def_dim(nc, "x", kNx, &dx));
  const int dims[3] = {dz, dy, dx};
  NC_OK(nc_def_var(nc, "packed", NC_SHORT, 3, dims, &v));
  const std::int16_t fill = -32767, missing = -32000;
  NC_OK(nc_def_var_fill(nc, v, 0, &fill));
  NC_OK(nc_put_att_short(nc, v, "missing_value", NC_SHORT, 1, &missing));
  if (double_attrs) {
    const double s = 0.01, o = 20;
    NC_OK(nc_put_att_double(nc, v, "scale_factor", NC_DOUBLE, 1, &s));
    NC_OK(nc_put_att_double(nc, v, "add_offset", NC_DOUBLE, 1, &o));
  } else {
    const float s = 0.5f, o = -3.0f;
    NC_OK(nc_put_att_float(nc, v, "scale_factor", NC_FLOAT, 1, &s));
    NC_OK(nc_put_att_float(nc, v, "add_offset", NC_FLOAT, 1, &o));
  }
  NC_OK(nc_put_att_text(nc, v, "units", 4, "degC"));
  NC_OK(nc_enddef(nc));
  NC_OK(nc_put_var_short(nc, v, values.data()));
  NC_OK(nc_close(nc));
}

TEST(ImporterNetcdf, FillAndPackingRecordedOrApplied) {
  TempDir dir;
  auto values = test_values<std::int16_t>(kNx * kNy * kNz);
  values[3] = -32767;   // fill
  values[11] = -32000;  // missing
  for (bool dbl : {false, true}) {
    SCOPED_TRACE(dbl ? "double attributes" : "float attributes");
    const std::string path = dir.file(dbl ? "pd.nc" : "pf.nc");
    write_packed(path, values, dbl);
    auto in = open_nc(path);
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    const auto& d = (*in)->describe();
    EXPECT_EQ(d.type, VoxelType::kI16);
    EXPECT_EQ(meta(d, "fill_value"), "-32767");
    EXPECT_EQ(meta(d, "missing_value"), "-32000");
    EXPECT_EQ(meta(d, "rescale_slope"), dbl ? "0.01" : "0.5");
    EXPECT_EQ(meta(d, "rescale_intercept"), dbl ? "20" : "-3");
    EXPECT_EQ(meta(d, "units"), "degC");
    expect_volume([&] { return open_nc(path); }, native_bytes(values));

    brickconv::ImportOptions o;
    o.rescale = true;
    auto r = open_nc(path, o);
    ASSERT_TRUE(r.is_ok()) << r.status().message();
    EXPECT_EQ(r.value()->describe().type, dbl ? VoxelType::kF64 : VoxelType::kF32);
    EXPECT_EQ(meta(r.value()->describe(), "netcdf.packed_type"), "int16");
    EXPECT_EQ(brickfmt::find_metadata(r.value()->describe().metadata, "rescale_slope"), nullptr);
    auto got = read_volume(**r, 1);
    ASSERT_TRUE(got.is_ok()) << got.status().message();
    for (std::size_t i = 0; i < values.size(); ++i) {
      const double expect = dbl ? values[i] * 0.01 + 20 : values[i] * 0.5 - 3;
      const double v = dbl ? values_of<double>(*got)[i] : values_of<float>(*got)[i];
      if (i == 3 || i == 11) {
        EXPECT_TRUE(std::isnan(v)) << i;
      } else if (dbl) {
        EXPECT_EQ(v, expect) << i;
      } else {
        EXPECT_EQ(static_cast<float>(v), static_cast<float>(expect)) << i;
      }
    }
  }
}

TEST(ImporterNetcdf, VariablesInGroups) {
  TempDir dir;
  const std::string path = dir.file("g.nc");
  const auto values = test_values<std::uint16_t>(kNx * kNy * kNz);
  int nc, g, dz, dy, dx, v, v2;
  NC_OK(nc_create(path.c_str(), NC_NETCDF4 | NC_CLOBBER, &nc));
  NC_OK(nc_def_grp(nc, "ocean", &g));
  NC_OK(nc_def_dim(nc, "z", kNz, &dz));
  NC_OK(nc_def_dim(nc, "y", kNy, &dy));
  NC_OK(nc_def_dim(nc, "x", kNx, &dx));
  const int dims[3] = {dz, dy, dx};
  NC_OK(nc_def_var(g, "temp", NC_USHORT, 3, dims, &v));
  NC_OK(nc_def_var(nc, "other", NC_USHORT, 3, dims, &v2));
  NC_OK(nc_enddef(nc));
  NC_OK(nc_put_var(g, v, values.data()));
  NC_OK(nc_put_var(nc, v2, values.data()));
  NC_OK(nc_close(nc));
  auto several = open_nc(path);
  ASSERT_FALSE(several.is_ok());
  EXPECT_EQ(several.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(several.status().message().find("ocean/temp"), std::string::npos) << several.status().message();
  EXPECT_NE(several.status().message().find("--variable"), std::string::npos);
  brickconv::ImportOptions o;
  o.variable = "/ocean/temp";
  auto in = open_nc(path, o);
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  expect_volume([&] { return open_nc(path, o); }, native_bytes(values));
}

TEST(ImporterNetcdf, ErrorsNameTheFileAndTheProblem) {
  TempDir dir;
  struct Case {
    std::string path;
    brickconv::ImportOptions options;
    ErrorCode code;
    std::string needle;
  };
  std::vector<Case> cases;
  cases.push_back({dir.file("missing.nc"), {}, ErrorCode::kIo, "missing.nc"});
  write_text(dir.file("text.nc"), "this is not netCDF at all, just text padding padding padding");
  cases.push_back({dir.file("text.nc"), {}, ErrorCode::kCorrupt, "not a readable netCDF file"});
  // Only 2-D variables.
  {
    int nc, dy, dx, v;
    const std::string p = dir.file("flat2d.nc");
    NC_OK(nc_create(p.c_str(), NC_CLOBBER, &nc));
    NC_OK(nc_def_dim(nc, "y", 3, &dy));
    NC_OK(nc_def_dim(nc, "x", 4, &dx));
    const int dims[2] = {dy, dx};
    NC_OK(nc_def_var(nc, "img", NC_FLOAT, 2, dims, &v));
    NC_OK(nc_close(nc));
    cases.push_back({p, {}, ErrorCode::kUnsupported, "no numeric 3-D or 4-D variable"});
    brickconv::ImportOptions o;
    o.variable = "img";
    cases.push_back({p, o, ErrorCode::kInvalidArgument, "has 2 dimensions"});
    o.variable = "nope";
    cases.push_back({p, o, ErrorCode::kInvalidArgument, "no variable 'nope' (variables: img (y=3, x=4; float))"});
  }
  // A text (char) variable.
  {
    int nc, d[3], v;
    const std::string p = dir.file("chars.nc");
    NC_OK(nc_create(p.c_str(), NC_CLOBBER, &nc));
    NC_OK(nc_def_dim(nc, "a", 2, &d[0]));
    NC_OK(nc_def_dim(nc, "b", 2, &d[1]));
    NC_OK(nc_def_dim(nc, "c", 2, &d[2]));
    NC_OK(nc_def_var(nc, "t", NC_CHAR, 3, d, &v));
    NC_OK(nc_close(nc));
    brickconv::ImportOptions o;
    o.variable = "t";
    cases.push_back({p, o, ErrorCode::kUnsupported, "type char"});
  }
  {
    brickconv::ImportOptions o;
    o.dataset = "/x";
    write_zyx(dir.file("ok.nc"), 0, NC_SHORT, test_values<std::int16_t>(kNx * kNy * kNz));
    cases.push_back({dir.file("ok.nc"), o, ErrorCode::kInvalidArgument, "--dataset applies to hdf5 input"});
  }
  for (const auto& c : cases) {
    SCOPED_TRACE(c.path);
    auto r = brickconv::open_volume(c.path, "netcdf", c.options);  // the registry refuses what netCDF does not take
    ASSERT_FALSE(r.is_ok());
    EXPECT_EQ(r.status().code(), c.code) << r.status().message();
    EXPECT_NE(r.status().message().find(c.needle), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find(c.path), std::string::npos) << r.status().message();
  }
}

TEST(ImporterNetcdf, DetectedByTheRegistry) {
  TempDir dir;
  write_zyx(dir.file("a.bin"), 0, NC_SHORT, test_values<std::int16_t>(kNx * kNy * kNz));          // by signature
  write_zyx(dir.file("b.nc"), NC_NETCDF4, NC_SHORT, test_values<std::int16_t>(kNx * kNy * kNz));  // by name
  for (const char* f : {"a.bin", "b.nc"}) {
    auto in = brickconv::open_volume(dir.file(f), "", {});
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    EXPECT_EQ((*in)->format_name(), "netcdf");
  }
  brickconv::ImportOptions o;
  o.variable = "v";
  write_text(dir.file("c.nrrd"), "NRRD0004\ntype: uint8\ndimension: 1\nsizes: 1\nencoding: raw\n\nx");
  auto wrong = brickconv::open_volume(dir.file("c.nrrd"), "", o);
  ASSERT_FALSE(wrong.is_ok());
  EXPECT_NE(wrong.status().message().find("--variable"), std::string::npos) << wrong.status().message();
}

TEST(ImporterNetcdf, TruncatedAndGarbledFilesGiveErrors) {
  TempDir dir;
  for (int cmode : {0, NC_64BIT_OFFSET, NC_64BIT_DATA, NC_NETCDF4}) {
    SCOPED_TRACE(cmode);
    const std::string good = dir.file("good.nc");
    write_zyx(good, cmode, NC_INT, test_values<std::int32_t>(kNx * kNy * kNz));
    const auto values = test_values<std::int32_t>(kNx * kNy * kNz);
    const auto bytes = read_file_bytes(good);
    // Every truncation of a classic file is an error (NetCDF-C itself would read zeros).
    if (cmode != NC_NETCDF4) {
      for (std::size_t cut = 0; cut < bytes.size(); cut += 7) {
        write_file(dir.file("cut.nc"), std::span(bytes).first(cut));
        auto r = brickconv::open_netcdf(brickconv::disk_files(), dir.file("cut.nc"), {});
        EXPECT_FALSE(r.is_ok()) << "truncated to " << cut << " of " << bytes.size() << " bytes";
      }
    }
    fuzz_file(
        bytes, dir.file("bad.nc"), 150, [](const std::string& p) { return open_nc(p); }, native_bytes(values));
  }
}

// --- files made by the netCDF tools ---------------------------------------------

constexpr const char* kCdl = R"CDL(netcdf ref {
dimensions:
  z = 3 ; y = 4 ; x = 5 ;
variables:
  double z(z) ; z:units = "mm" ;
  double y(y) ; y:units = "mm" ;
  double x(x) ; x:units = "mm" ;
  short density(z, y, x) ;
    density:long_name = "made by ncgen" ;
    density:_FillValue = -999s ;
data:
  z = 0, 2.5, 5 ;
  y = 0, 0.5, 1, 1.5 ;
  x = 10, 10.5, 11, 11.5, 12 ;
  density =
    1, -2, 3, -4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20,
    -32768, 32767, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17,
    100, 200, 300, 400, 500, 600, 700, 800, 900, 1000, 1100, 1200, 1300, 1400, 1500, 1600, 1700, 1800, 1900, _ ;
}
)CDL";

// The values ncdump prints for variable `var` (file order); its fill marker "_" becomes `fill`.
std::optional<std::vector<double>> ncdump_values(const std::string& ncdump, const std::string& path,
                                                 const std::string& var, double fill) {
  auto text = capture(ncdump + " -v " + var + " -p 9,17 " + path);
  if (!text) return std::nullopt;
  const auto data = text->find("data:");
  const auto start = data == std::string::npos ? data : text->find(" " + var + " =", data);
  if (start == std::string::npos) return std::nullopt;
  const auto eq = text->find('=', start);
  const auto end = text->find(';', eq);
  const std::string body = text->substr(eq + 1, end - eq - 1);
  std::vector<double> v;
  for (std::size_t pos = 0; pos <= body.size();) {
    auto comma = body.find(',', pos);
    if (comma == std::string::npos) comma = body.size();
    std::string item = body.substr(pos, comma - pos);
    item.erase(0, item.find_first_not_of(" \t\r\n"));
    item.erase(item.find_last_not_of(" \t\r\n") + 1);
    if (!item.empty()) v.push_back(item == "_" ? fill : std::strtod(item.c_str(), nullptr));
    pos = comma + 1;
  }
  return v;
}

TEST(ImporterNetcdf, FilesFromNcgenMatchNcdumpValueForValue) {
  const auto ncgen = find_tool({"ncgen"});
  const auto ncdump = find_tool({"ncdump"});
  const auto nccopy = find_tool({"nccopy"});
  if (!ncgen || !ncdump) GTEST_SKIP() << "ncgen/ncdump not installed (apt-get install netcdf-bin)";
  TempDir dir;
  write_text(dir.file("ref.cdl"), kCdl);
  std::vector<std::string> files;
  // ncgen -k: 1 classic, 2 64-bit offset, 3 netCDF-4, 4 netCDF-4 classic model, 5 CDF-5.
  for (int k = 1; k <= 5; ++k) {
    const std::string out = dir.file("ref" + std::to_string(k) + ".nc");
    ASSERT_EQ(run_command(*ncgen + " -k " + std::to_string(k) + " -b -o " + out + " " + dir.file("ref.cdl")), 0);
    files.push_back(out);
  }
  if (nccopy) {  // netCDF-4, deflated, in chunks that do not divide the extents
    const std::string out = dir.file("copy.nc");
    ASSERT_EQ(run_command(*nccopy + " -k nc4 -d 5 -s -c z/2,y/3,x/4 " + files[0] + " " + out), 0);
    files.push_back(out);
  }
  for (const auto& f : files) {
    SCOPED_TRACE(f);
    auto ref = ncdump_values(*ncdump, f, "density", -999);
    ASSERT_TRUE(ref.has_value());
    ASSERT_EQ(ref->size(), 60u);
    auto in = open_nc(f);
    ASSERT_TRUE(in.is_ok()) << in.status().message();
    const auto& d = (*in)->describe();
    EXPECT_EQ(d.dims, (brickfmt::Vec3u{5, 4, 3}));
    EXPECT_EQ(d.spacing, (brickfmt::Vec3d{0.5, 0.5, 2.5}));
    EXPECT_EQ(d.origin, (brickfmt::Vec3d{10, 0, 0}));
    EXPECT_EQ(meta(d, "fill_value"), "-999");
    EXPECT_EQ(meta(d, "spatial_units"), "mm");
    const auto level0 = values_of<std::int16_t>(level0_via_brick(**in, f + ".brick"));
    ASSERT_EQ(level0.size(), ref->size());
    for (std::size_t i = 0; i < level0.size(); ++i) EXPECT_EQ(level0[i], (*ref)[i]) << "voxel " << i;
  }
}

}  // namespace
