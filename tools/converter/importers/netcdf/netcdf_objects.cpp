#include "netcdf_objects.hpp"

#include <array>
#include <cctype>
#include <tuple>

#include "importer_common.hpp"

namespace brickconv::detail {

using brickfmt::VoxelType;

namespace {
constexpr std::size_t kMaxListedVariables = 100000;
constexpr std::size_t kMaxAttributeValues = 4096;
constexpr std::size_t kMaxAttributeText = 1 << 20;
constexpr std::size_t kMaxAttributesRecorded = 256;
}  // namespace

bool is_numeric(nc_type t) { return t >= NC_BYTE && t <= NC_UINT64 && t != NC_CHAR; }

const char* nc_type_text(nc_type t) {
  static constexpr std::pair<nc_type, const char*> kNames[] = {
      {NC_BYTE, "byte"},   {NC_CHAR, "char"},     {NC_SHORT, "short"},   {NC_INT, "int"},
      {NC_FLOAT, "float"}, {NC_DOUBLE, "double"}, {NC_UBYTE, "ubyte"},   {NC_USHORT, "ushort"},
      {NC_UINT, "uint"},   {NC_INT64, "int64"},   {NC_UINT64, "uint64"}, {NC_STRING, "string"}};
  for (const auto& [k, name] : kNames) {
    if (k == t) return name;
  }
  return "user-defined";
}

std::optional<VoxelType> map_type(nc_type t, bool as_unsigned) {
  // (type, as stored, with _Unsigned = "true")
  static constexpr std::tuple<nc_type, VoxelType, VoxelType> kTypes[] = {
      {NC_BYTE, VoxelType::kI8, VoxelType::kU8},    {NC_UBYTE, VoxelType::kU8, VoxelType::kU8},
      {NC_SHORT, VoxelType::kI16, VoxelType::kU16}, {NC_USHORT, VoxelType::kU16, VoxelType::kU16},
      {NC_INT, VoxelType::kI32, VoxelType::kU32},   {NC_UINT, VoxelType::kU32, VoxelType::kU32},
      {NC_INT64, VoxelType::kI64, VoxelType::kU64}, {NC_UINT64, VoxelType::kU64, VoxelType::kU64},
      {NC_FLOAT, VoxelType::kF32, VoxelType::kF32}, {NC_DOUBLE, VoxelType::kF64, VoxelType::kF64}};
  for (const auto& [k, plain, unsigned_] : kTypes) {
    if (k == t) return as_unsigned ? unsigned_ : plain;
  }
  return std::nullopt;
}

// --- attributes ------------------------------------------------------------

std::optional<std::vector<double>> att_numbers(int g, int v, const char* name, nc_type* type_out) {
  nc_type t = NC_NAT;
  std::size_t len = 0;
  if (nc_inq_att(g, v, name, &t, &len) != NC_NOERR || !is_numeric(t) || len == 0 || len > kMaxAttributeValues)
    return std::nullopt;
  std::vector<double> out(len);
  const int rc = nc_get_att_double(g, v, name, out.data());
  if (rc != NC_NOERR && rc != NC_ERANGE) return std::nullopt;
  if (type_out) *type_out = t;
  return out;
}

std::optional<std::string> att_text(int g, int v, const char* name) {
  nc_type t = NC_NAT;
  std::size_t len = 0;
  if (nc_inq_att(g, v, name, &t, &len) != NC_NOERR || len > kMaxAttributeText) return std::nullopt;
  if (t == NC_CHAR) {
    std::string s(len, '\0');
    if (len && nc_get_att_text(g, v, name, s.data()) != NC_NOERR) return std::nullopt;
    return std::string(trim(s.substr(0, s.find('\0'))));
  }
  if (t == NC_STRING && len > 0 && len <= kMaxAttributeValues) {
    std::vector<char*> strings(len, nullptr);
    if (nc_get_att_string(g, v, name, strings.data()) != NC_NOERR) return std::nullopt;
    std::string s;
    for (char* p : strings) {
      if (!s.empty()) s += ", ";
      if (p && s.size() < kMaxAttributeText) s += p;
    }
    nc_free_string(len, strings.data());
    return s;
  }
  return std::nullopt;
}

// Every attribute of variable v (or NC_GLOBAL) as metadata under `prefix`.
void record_attributes(int g, int v, const std::string& prefix, brickfmt::Metadata& md) {
  int n = 0;
  if (nc_inq_varnatts(g, v, &n) != NC_NOERR) return;
  for (int i = 0; i < n && static_cast<std::size_t>(i) < kMaxAttributesRecorded; ++i) {
    char name[NC_MAX_NAME + 1] = {};
    if (nc_inq_attname(g, v, i, name) != NC_NOERR) continue;
    if (auto text = att_text(g, v, name)) {
      brickfmt::set_metadata(md, prefix + name, clip_text(*text));
    } else if (auto nums = att_numbers(g, v, name)) {
      brickfmt::set_metadata(md, prefix + name, clip_text(format_doubles(*nums)));
    }
  }
}

// --- variables and dimensions ----------------------------------------------

std::string dim_name(int g, int dimid) {
  char name[NC_MAX_NAME + 1] = {};
  if (nc_inq_dimname(g, dimid, name) != NC_NOERR) return "?";
  return name;
}

std::size_t dim_len(int g, int dimid) {
  std::size_t n = 0;
  if (nc_inq_dimlen(g, dimid, &n) != NC_NOERR) return 0;
  return n;
}

void collect_variables(int g, const std::string& prefix, int depth, std::vector<VarRef>& out) {
  int nvars = 0;
  if (nc_inq_nvars(g, &nvars) != NC_NOERR) return;
  for (int v = 0; v < nvars && out.size() < kMaxListedVariables; ++v) {
    int nd = 0;
    if (nc_inq_varndims(g, v, &nd) != NC_NOERR || nd < 0 || nd > NC_MAX_VAR_DIMS) continue;
    VarRef r;
    r.group = g;
    r.varid = v;
    r.dimids.resize(static_cast<std::size_t>(nd));
    char name[NC_MAX_NAME + 1] = {};
    if (const int rc = nc_inq_var(g, v, name, &r.xtype, nullptr, r.dimids.data(), nullptr); rc != NC_NOERR) {
      r.path = prefix + "#" + std::to_string(v);
      r.error = nc_text(rc);
      r.xtype = NC_NAT;
      r.dimids.clear();
      out.push_back(std::move(r));
      continue;
    }
    r.path = prefix + name;
    out.push_back(std::move(r));
  }
  int ngroups = 0;
  if (depth >= 32 || nc_inq_grps(g, &ngroups, nullptr) != NC_NOERR || ngroups <= 0) return;
  std::vector<int> ids(static_cast<std::size_t>(ngroups));
  if (nc_inq_grps(g, nullptr, ids.data()) != NC_NOERR) return;
  for (int id : ids) {
    char name[NC_MAX_NAME + 1] = {};
    if (nc_inq_grpname(id, name) == NC_NOERR) collect_variables(id, prefix + name + "/", depth + 1, out);
  }
}

std::string describe_variable(const VarRef& r) {
  if (!r.error.empty()) return "variable " + r.path + " (unreadable: " + r.error + ")";
  std::string s = r.path + " (";
  for (std::size_t i = 0; i < r.dimids.size(); ++i) {
    s += (i ? ", " : "") + dim_name(r.group, r.dimids[i]) + "=" + std::to_string(dim_len(r.group, r.dimids[i]));
  }
  return s + (r.dimids.empty() ? "" : "; ") + nc_type_text(r.xtype) + ")";
}

std::string list_variables(const std::vector<VarRef>& vars) {
  std::string s;
  std::size_t shown = 0;
  for (const auto& r : vars) {
    if (r.dimids.size() < 2 && r.error.empty()) continue;  // coordinates and scalars
    if (++shown > 20) {
      s += ", ...";
      break;
    }
    s += (s.empty() ? "" : ", ") + describe_variable(r);
  }
  return s.empty() ? "none with 2 or more dimensions" : s;
}

// The 1-D coordinate variable of a dimension: same name, same dimension, found
// in the variable's group or a parent group (where netCDF-4 dimensions may live).
std::optional<std::pair<int, int>> find_coordinate(int g, int dimid, const std::string& name) {
  for (int depth = 0; depth < 32; ++depth) {
    int v = -1, nd = 0;
    if (nc_inq_varid(g, name.c_str(), &v) == NC_NOERR && nc_inq_varndims(g, v, &nd) == NC_NOERR && nd == 1) {
      int d = -1;
      if (nc_inq_vardimid(g, v, &d) == NC_NOERR && d == dimid) return std::pair{g, v};
    }
    int parent = -1;
    if (nc_inq_grp_parent(g, &parent) != NC_NOERR) break;
    g = parent;
  }
  return std::nullopt;
}

// 'X', 'Y', 'Z', 'T' or 0 (unknown), from a coordinate's attributes, then the name.
char axis_of(int g, int dimid) {
  const std::string name = dim_name(g, dimid);
  if (auto coord = find_coordinate(g, dimid, name)) {
    const auto [cg, cv] = *coord;
    if (auto a = att_text(cg, cv, "axis"); a && a->size() == 1) {
      const char c = static_cast<char>(std::toupper(static_cast<unsigned char>((*a)[0])));
      if (c == 'X' || c == 'Y' || c == 'Z' || c == 'T') return c;
    }
    if (auto sn = att_text(cg, cv, "standard_name")) {
      const std::string s = to_lower(*sn);
      if (s == "longitude" || s == "projection_x_coordinate" || s == "grid_longitude") return 'X';
      if (s == "latitude" || s == "projection_y_coordinate" || s == "grid_latitude") return 'Y';
      if (s == "depth" || s == "height" || s == "altitude" || s == "air_pressure") return 'Z';
      if (s == "time") return 'T';
    }
    if (auto u = att_text(cg, cv, "units"); u && to_lower(*u).find(" since ") != std::string::npos) return 'T';
    if (auto p = att_text(cg, cv, "positive"); p && (iequals(*p, "up") || iequals(*p, "down"))) return 'Z';
  }
  static constexpr std::array<std::pair<std::string_view, char>, 27> kNames{{
      {"x", 'X'},    {"lon", 'X'},   {"longitude", 'X'}, {"nx", 'X'},    {"xdim", 'X'}, {"x_dim", 'X'},
      {"y", 'Y'},    {"lat", 'Y'},   {"latitude", 'Y'},  {"ny", 'Y'},    {"ydim", 'Y'}, {"y_dim", 'Y'},
      {"z", 'Z'},    {"depth", 'Z'}, {"height", 'Z'},    {"level", 'Z'}, {"lev", 'Z'},  {"nz", 'Z'},
      {"zdim", 'Z'}, {"z_dim", 'Z'}, {"altitude", 'Z'},  {"plev", 'Z'},  {"time", 'T'}, {"t", 'T'},
      {"nt", 'T'},   {"times", 'T'}, {"record", 'T'},
  }};
  const std::string lower = to_lower(name);
  for (const auto& [n, a] : kNames) {
    if (lower == n) return a;
  }
  return 0;
}

}  // namespace brickconv::detail
