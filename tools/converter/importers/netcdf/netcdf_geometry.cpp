#include "netcdf_geometry.hpp"

#include <netcdf.h>

#include <cctype>
#include <cmath>
#include <optional>

#include "importer_common.hpp"
#include "netcdf_objects.hpp"

namespace brickconv::detail {
namespace {

constexpr std::uint64_t kMaxCoordinateValues = std::uint64_t{1} << 24;
constexpr std::size_t kMaxRecordedCoordinates = 65536;

struct AxisGeometry {
  bool have = false;  // a usable coordinate variable
  double origin = 0, spacing = 1, direction = 1;
  bool uniform = true;
  std::string coordinate, units;
  std::vector<double> values;
};

std::optional<std::string> spatial_unit(const std::string& u) {
  const std::string s = to_lower(trim(u));
  if (s == "m" || s == "meter" || s == "meters" || s == "metre" || s == "metres") return "m";
  if (s == "mm" || s == "millimeter" || s == "millimeters" || s == "millimetre" || s == "millimetres") return "mm";
  if (s == "um" || s == "micron" || s == "microns" || s == "micrometer" || s == "micrometers" || s == "micrometre" ||
      s == "micrometres" || s == "\xc2\xb5m")
    return "um";
  return std::nullopt;
}

// Reads the coordinate variable of a dimension and decides whether it is uniform.
AxisGeometry read_axis(int g, int dimid, std::size_t n, char axis_letter, std::vector<std::string>& warnings,
                       const std::string& where) {
  AxisGeometry a;
  const std::string name = dim_name(g, dimid);
  auto coord = find_coordinate(g, dimid, name);
  if (!coord) return a;
  const auto [cg, cv] = *coord;
  nc_type t = NC_NAT;
  if (nc_inq_vartype(cg, cv, &t) != NC_NOERR || !is_numeric(t) || n == 0 || n > kMaxCoordinateValues) return a;
  std::vector<double> c(n);
  const int rc = nc_get_var_double(cg, cv, c.data());
  if (rc != NC_NOERR && rc != NC_ERANGE) {
    warnings.push_back(where + "coordinate variable '" + name + "' could not be read (" + nc_text(rc) + "); axis " +
                       axis_letter + " gets spacing 1");
    return a;
  }
  for (double v : c) {
    if (!std::isfinite(v)) {
      warnings.push_back(where + "coordinate variable '" + name + "' holds non-finite values; axis " + axis_letter +
                         " gets spacing 1");
      return a;
    }
  }
  a.coordinate = name;
  if (auto u = att_text(cg, cv, "units")) a.units = *u;
  a.have = true;
  a.origin = c[0];
  if (n < 2) return a;
  const double step = (c[n - 1] - c[0]) / static_cast<double>(n - 1);
  if (step == 0 || !std::isfinite(step)) {
    warnings.push_back(where + "coordinate variable '" + name + "' does not change; axis " + axis_letter +
                       " gets spacing 1");
    a.have = false;
    return a;
  }
  double max_abs = 0;
  for (double v : c) max_abs = std::max(max_abs, std::abs(v));
  // A thousandth of a step, plus float32's own rounding of large coordinates.
  const double tol = 1e-3 * std::abs(step) + (t == NC_FLOAT ? 8.0 * 0x1p-24 * max_abs : 1e-12 * max_abs);
  double min_step = INFINITY, max_step = -INFINITY;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::abs(c[i] - (c[0] + static_cast<double>(i) * step)) > tol) a.uniform = false;
    if (i > 0) {
      min_step = std::min(min_step, c[i] - c[i - 1]);
      max_step = std::max(max_step, c[i] - c[i - 1]);
    }
  }
  a.spacing = std::abs(step);
  a.direction = step < 0 ? -1 : 1;
  if (!a.uniform) {
    a.values = std::move(c);
    warnings.push_back(where + "axis " + std::string(1, axis_letter) + " (coordinate '" + name +
                       "') is not uniform (steps " + format_double(min_step) + " to " + format_double(max_step) +
                       "); stored with its mean spacing " + format_double(a.spacing) +
                       ", the coordinates are kept in metadata as netcdf.coordinates." +
                       static_cast<char>(std::tolower(axis_letter)));
  }
  return a;
}

}  // namespace

void apply_coordinates(int group, const std::array<int, 3>& dimids, brickfmt::VolumeDesc& desc,
                       std::vector<std::string>& warnings, const std::string& where) {
  auto set = [&](const std::string& k, std::string v) { brickfmt::set_metadata(desc.metadata, k, std::move(v)); };
  std::array<std::array<double, 3>, 3> rows{};
  bool any = false;
  std::string units_text;
  std::optional<std::string> common_unit;
  bool units_agree = true;
  for (std::size_t k = 0; k < 3; ++k) {
    const char letter = "XYZ"[k];
    const AxisGeometry a = read_axis(group, dimids[k], desc.dims[k], letter, warnings, where);
    rows[k][k] = a.direction;
    if (!a.have) {
      units_agree = false;
      continue;
    }
    any = true;
    desc.origin[k] = a.origin;
    desc.spacing[k] = a.spacing;
    const char lower = static_cast<char>(std::tolower(letter));
    if (!a.units.empty()) units_text += (units_text.empty() ? "" : ", ") + std::string(1, lower) + ": " + a.units;
    auto u = spatial_unit(a.units);
    if (!u || (common_unit && *common_unit != *u)) units_agree = false;
    if (u) common_unit = u;
    if (!a.uniform) {
      const std::size_t shown = std::min(a.values.size(), kMaxRecordedCoordinates);
      set(std::string("netcdf.coordinates.") + lower,
          format_doubles(std::span(a.values).first(shown)) + (a.values.size() > shown ? " ..." : ""));
    }
  }
  if (any) {
    set("origin_source", "coordinate variables");
    set("direction", format_direction(rows));
    if (!units_text.empty()) set("netcdf.coordinate_units", clip_text(units_text));
    if (units_agree && common_unit) set("spatial_units", *common_unit);
  }
}

}  // namespace brickconv::detail
