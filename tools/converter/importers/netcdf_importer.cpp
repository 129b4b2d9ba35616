// NetCDF through NetCDF-C: classic (CDF-1), 64-bit offset (CDF-2), CDF-5 and
// netCDF-4 / netCDF-4 classic (HDF5-based) files, groups included.
//
// The variable: --variable NAME (or group/NAME), else the only 3-D numeric
// variable, else the only 4-D one. A 4-D variable's time axis (the dimension
// whose coordinate says axis "T", else the unlimited one, else the first) is cut
// at --time T. Spatial axes: the last dimension is x, the one before it y, the
// first z (C order, as CF recommends), unless the dimensions' names or their
// coordinate variables' `axis` / `standard_name` attributes say otherwise, so a
// variable declared (x, y, z) is read as such and transposed on the way in.
//
// Geometry from 1-D coordinate variables: a uniform axis gives spacing and
// origin; a non-uniform one is stored with its mean step, its values recorded
// under netcdf.coordinates.<axis>, and a warning. Packing (scale_factor,
// add_offset) is recorded as rescale_slope / rescale_intercept; with --rescale
// it is applied instead and the volume stored as float32 or float64, _FillValue
// and missing_value voxels becoming NaN.
//
// Slabs are read with nc_get_vara in blocks of whole slices aligned to the
// variable's chunking (slab_blocks.hpp); NetCDF-C converts to native byte order.
#include <netcdf.h>

#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>

#include "data_source.hpp"
#include "importer_common.hpp"
#include "importers.hpp"
#include "netcdf_classic_layout.hpp"
#include "slab_blocks.hpp"

namespace brickconv {
namespace {

using brickfmt::Status;
using brickfmt::VoxelType;
using namespace detail;

constexpr std::size_t kMaxListedVariables = 100000;
constexpr std::size_t kMaxAttributeValues = 4096;
constexpr std::size_t kMaxAttributeText = 1 << 20;
constexpr std::size_t kMaxMetadataText = 4096;
constexpr std::size_t kMaxAttributesRecorded = 256;
constexpr std::uint64_t kMaxCoordinateValues = std::uint64_t{1} << 24;
constexpr std::size_t kMaxRecordedCoordinates = 65536;

std::string nc_text(int rc) { return nc_strerror(rc); }

// Owns an open netCDF id; closes it on every path.
class NcHandle {
 public:
  explicit NcHandle(int id) : id_(id) {}
  NcHandle(NcHandle&& o) noexcept : id_(std::exchange(o.id_, -1)) {}
  NcHandle& operator=(NcHandle&&) = delete;
  ~NcHandle() {
    if (id_ >= 0) nc_close(id_);
  }
  int id() const { return id_; }

 private:
  int id_;
};

bool is_numeric(nc_type t) { return t >= NC_BYTE && t <= NC_UINT64 && t != NC_CHAR; }

const char* nc_type_text(nc_type t) {
  switch (t) {
    case NC_BYTE:
      return "byte";
    case NC_CHAR:
      return "char";
    case NC_SHORT:
      return "short";
    case NC_INT:
      return "int";
    case NC_FLOAT:
      return "float";
    case NC_DOUBLE:
      return "double";
    case NC_UBYTE:
      return "ubyte";
    case NC_USHORT:
      return "ushort";
    case NC_UINT:
      return "uint";
    case NC_INT64:
      return "int64";
    case NC_UINT64:
      return "uint64";
    case NC_STRING:
      return "string";
    default:
      return "user-defined";
  }
}

std::optional<VoxelType> map_type(nc_type t, bool as_unsigned) {
  switch (t) {
    case NC_BYTE:
      return as_unsigned ? VoxelType::kU8 : VoxelType::kI8;
    case NC_UBYTE:
      return VoxelType::kU8;
    case NC_SHORT:
      return as_unsigned ? VoxelType::kU16 : VoxelType::kI16;
    case NC_USHORT:
      return VoxelType::kU16;
    case NC_INT:
      return as_unsigned ? VoxelType::kU32 : VoxelType::kI32;
    case NC_UINT:
      return VoxelType::kU32;
    case NC_INT64:
      return as_unsigned ? VoxelType::kU64 : VoxelType::kI64;
    case NC_UINT64:
      return VoxelType::kU64;
    case NC_FLOAT:
      return VoxelType::kF32;
    case NC_DOUBLE:
      return VoxelType::kF64;
    default:
      return std::nullopt;
  }
}

std::string clip(std::string s) {
  if (s.size() > kMaxMetadataText) s = s.substr(0, kMaxMetadataText) + "...";
  return s;
}

// --- attributes ------------------------------------------------------------

std::optional<std::vector<double>> att_numbers(int g, int v, const char* name, nc_type* type_out = nullptr) {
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
      brickfmt::set_metadata(md, prefix + name, clip(*text));
    } else if (auto nums = att_numbers(g, v, name)) {
      brickfmt::set_metadata(md, prefix + name, clip(format_doubles(*nums)));
    }
  }
}

// --- variables and dimensions ----------------------------------------------

struct VarRef {
  int group = -1, varid = -1;
  std::string path;  // "temp", "ocean/temp"
  nc_type xtype = NC_NAT;
  std::vector<int> dimids;
  std::string error;  // set when NetCDF-C cannot describe the variable
};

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

// --- geometry ----------------------------------------------------------------

std::optional<std::string> spatial_unit(const std::string& u) {
  const std::string s = to_lower(trim(u));
  if (s == "m" || s == "meter" || s == "meters" || s == "metre" || s == "metres") return "m";
  if (s == "mm" || s == "millimeter" || s == "millimeters" || s == "millimetre" || s == "millimetres") return "mm";
  if (s == "um" || s == "micron" || s == "microns" || s == "micrometer" || s == "micrometers" || s == "micrometre" ||
      s == "micrometres" || s == "\xc2\xb5m")
    return "um";
  return std::nullopt;
}

struct AxisGeometry {
  bool have = false;  // a usable coordinate variable
  double origin = 0, spacing = 1, direction = 1;
  bool uniform = true;
  std::string coordinate, units;
  std::vector<double> values;
};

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

// --- reading -----------------------------------------------------------------

template <class F>
void visit_type(VoxelType t, F&& f) {
  switch (t) {
    case VoxelType::kU8:
      f(std::uint8_t{});
      break;
    case VoxelType::kI8:
      f(std::int8_t{});
      break;
    case VoxelType::kU16:
      f(std::uint16_t{});
      break;
    case VoxelType::kI16:
      f(std::int16_t{});
      break;
    case VoxelType::kU32:
      f(std::uint32_t{});
      break;
    case VoxelType::kI32:
      f(std::int32_t{});
      break;
    case VoxelType::kU64:
      f(std::uint64_t{});
      break;
    case VoxelType::kI64:
      f(std::int64_t{});
      break;
    case VoxelType::kF32:
      f(float{});
      break;
    case VoxelType::kF64:
      f(double{});
      break;
  }
}

template <class T>
T load(const std::byte* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

struct Rescale {
  bool apply = false;
  double scale = 1, offset = 0;
  std::vector<double> missing;  // _FillValue and missing_value, in packed units
};

struct Layout {
  int group = -1, varid = -1;
  std::size_t ndims = 0;
  std::vector<std::size_t> len;  // per file dimension
  int time_pos = -1;             // -1: no time dimension
  std::size_t time_index = 0;
  std::array<std::size_t, 3> pos{};  // file dimension of x, y, z
  VoxelType file_type = VoxelType::kU8;
  Rescale rescale;
};

class NetcdfInput final : public VolumeInput {
 public:
  NetcdfInput(brickfmt::VolumeDesc desc, NcHandle file, Layout layout, std::uint64_t block_slices,
              std::vector<std::string> warnings)
      : desc_(std::move(desc)),
        file_(std::move(file)),
        lay_(std::move(layout)),
        blocks_(desc_.dims[0] * desc_.dims[1] * desc_.voxel_bytes(), desc_.dims[2], block_slices),
        warnings_(std::move(warnings)) {}
  std::string_view format_name() const override { return "netcdf"; }
  const brickfmt::VolumeDesc& describe() const override { return desc_; }
  std::vector<std::string> warnings() const override { return warnings_; }

  Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override {
    BRICKFMT_RETURN_IF_ERROR(check_slab_request(desc_, z0, nz, out.size()));
    try {
      return blocks_.read(z0, nz, out, [this](std::uint64_t bz, std::uint64_t bn, std::span<std::byte> dst) {
        return read_block(bz, bn, dst);
      });
    } catch (const std::bad_alloc&) {
      return brickfmt::out_of_memory("netCDF '" + source_ + "': out of memory reading slices");
    }
  }

  void set_source(std::string s) { source_ = std::move(s); }

 private:
  // The file's own order already puts x fastest, then y, then z (a time
  // dimension, read with count 1, may sit anywhere).
  bool identity() const { return lay_.pos[2] < lay_.pos[1] && lay_.pos[1] < lay_.pos[0]; }

  Status read_block(std::uint64_t bz, std::uint64_t bn, std::span<std::byte> dst) {
    std::vector<std::size_t> start(lay_.ndims, 0), count(lay_.len);
    if (lay_.time_pos >= 0) {
      start[static_cast<std::size_t>(lay_.time_pos)] = lay_.time_index;
      count[static_cast<std::size_t>(lay_.time_pos)] = 1;
    }
    start[lay_.pos[2]] = bz;
    count[lay_.pos[2]] = bn;
    const bool direct = identity() && !lay_.rescale.apply;
    std::byte* raw = dst.data();
    if (!direct) {
      scratch_.resize(desc_.dims[0] * desc_.dims[1] * bn * brickfmt::voxel_type_size(lay_.file_type));
      raw = scratch_.data();
    }
    const int rc = nc_get_vara(lay_.group, lay_.varid, start.data(), count.data(), raw);
    if (rc != NC_NOERR)
      return brickfmt::corrupt("netCDF '" + source_ + "': reading slices " + std::to_string(bz) + ".." +
                               std::to_string(bz + bn - 1) + ": " + nc_text(rc));
    if (!direct) transform(raw, dst.data(), count, bn);
    return Status::ok();
  }

  // File order (any axis order, source type) → x fastest in the stored type.
  void transform(const std::byte* src, std::byte* dst, const std::vector<std::size_t>& count, std::uint64_t bn) {
    std::vector<std::uint64_t> stride(lay_.ndims, 1);
    for (std::size_t p = lay_.ndims - 1; p > 0; --p) stride[p - 1] = stride[p] * count[p];
    const std::uint64_t sx = stride[lay_.pos[0]], sy = stride[lay_.pos[1]], sz = stride[lay_.pos[2]];
    const std::uint64_t nx = desc_.dims[0], ny = desc_.dims[1];
    visit_type(lay_.file_type, [&](auto src_tag) {
      using S = decltype(src_tag);
      if (!lay_.rescale.apply) {
        for (std::uint64_t z = 0; z < bn; ++z)
          for (std::uint64_t y = 0; y < ny; ++y) {
            const std::byte* row = src + (z * sz + y * sy) * sizeof(S);
            for (std::uint64_t x = 0; x < nx; ++x, dst += sizeof(S))
              std::memcpy(dst, row + x * sx * sizeof(S), sizeof(S));
          }
        return;
      }
      visit_type(desc_.type, [&](auto dst_tag) {
        using D = decltype(dst_tag);
        if constexpr (std::is_floating_point_v<D>) {
          const Rescale& r = lay_.rescale;
          for (std::uint64_t z = 0; z < bn; ++z)
            for (std::uint64_t y = 0; y < ny; ++y) {
              const std::byte* row = src + (z * sz + y * sy) * sizeof(S);
              for (std::uint64_t x = 0; x < nx; ++x, dst += sizeof(D)) {
                const double v = static_cast<double>(load<S>(row + x * sx * sizeof(S)));
                bool missing = false;
                for (double m : r.missing) missing |= v == m;
                const D out = missing ? std::numeric_limits<D>::quiet_NaN() : static_cast<D>(v * r.scale + r.offset);
                std::memcpy(dst, &out, sizeof out);
              }
            }
        }
      });
    });
  }

  brickfmt::VolumeDesc desc_;
  NcHandle file_;
  Layout lay_;
  SlabBlocks blocks_;
  std::vector<std::string> warnings_;
  std::vector<std::byte> scratch_;
  std::string source_;
};

const char* format_text(int fmt) {
  switch (fmt) {
    case NC_FORMAT_CLASSIC:
      return "classic";
    case NC_FORMAT_64BIT_OFFSET:
      return "64-bit offset";
    case NC_FORMAT_CDF5:
      return "cdf5";
    case NC_FORMAT_NETCDF4:
      return "netCDF-4";
    case NC_FORMAT_NETCDF4_CLASSIC:
      return "netCDF-4 classic model";
    default:
      return "unknown";
  }
}

Status pick_variable(const std::string& where, int ncid, const ImportOptions& options, VarRef& out) {
  std::vector<VarRef> vars;
  collect_variables(ncid, "", 0, vars);
  if (options.variable) {
    std::string want = *options.variable;
    if (!want.empty() && want[0] == '/') want.erase(0, 1);
    for (const auto& r : vars) {
      if (r.path == want) {
        out = r;
        return Status::ok();
      }
    }
    return brickfmt::invalid_argument(where + "no variable '" + *options.variable +
                                      "' (variables: " + list_variables(vars) + ")");
  }
  std::vector<const VarRef*> three, four;
  for (const auto& r : vars) {
    if (!is_numeric(r.xtype)) continue;
    if (r.dimids.size() == 3) three.push_back(&r);
    if (r.dimids.size() == 4) four.push_back(&r);
  }
  const auto& pick = !three.empty() ? three : four;
  if (pick.size() == 1) {
    out = *pick[0];
    return Status::ok();
  }
  if (pick.empty())
    return brickfmt::unsupported(where +
                                 "no numeric 3-D or 4-D variable to convert (variables: " + list_variables(vars) + ")");
  std::string names;
  for (const auto* r : pick) names += (names.empty() ? "" : ", ") + describe_variable(*r);
  return brickfmt::invalid_argument(where + std::to_string(pick.size()) + " variables with " +
                                    std::to_string(pick[0]->dimids.size()) +
                                    " dimensions; choose one with --variable: " + names);
}

// Which file dimension is time (4-D) and which are x, y, z.
Status map_axes(const std::string& where, const VarRef& var, const ImportOptions& options, Layout& lay,
                std::string& axis_note) {
  const std::size_t nd = var.dimids.size();
  std::vector<char> axis(nd);
  for (std::size_t i = 0; i < nd; ++i) axis[i] = axis_of(var.group, var.dimids[i]);
  lay.time_pos = -1;
  if (nd == 4) {
    for (std::size_t i = 0; i < nd && lay.time_pos < 0; ++i) {
      if (axis[i] == 'T') lay.time_pos = static_cast<int>(i);
    }
    if (lay.time_pos < 0) {
      int nu = 0;
      if (nc_inq_unlimdims(var.group, &nu, nullptr) == NC_NOERR && nu > 0 && nu <= 1024) {
        std::vector<int> unlim(static_cast<std::size_t>(nu));
        if (nc_inq_unlimdims(var.group, &nu, unlim.data()) == NC_NOERR) {
          for (std::size_t i = 0; i < nd && lay.time_pos < 0; ++i) {
            for (int u : unlim) {
              if (u == var.dimids[i]) lay.time_pos = static_cast<int>(i);
            }
          }
        }
      }
    }
    if (lay.time_pos < 0) lay.time_pos = 0;
    const auto tp = static_cast<std::size_t>(lay.time_pos);
    const std::size_t steps = lay.len[tp];
    const std::string tname = dim_name(var.group, var.dimids[tp]);
    if (steps == 0)
      return brickfmt::unsupported(where + "variable '" + var.path + "' has no time steps (dimension '" + tname +
                                   "' is empty)");
    if (!options.time_index) {
      if (steps != 1)
        return brickfmt::invalid_argument(where + "variable '" + var.path + "' has " + std::to_string(steps) +
                                          " time steps (dimension '" + tname + "'); choose one with --time 0.." +
                                          std::to_string(steps - 1));
      lay.time_index = 0;
    } else if (*options.time_index >= steps) {
      return brickfmt::invalid_argument(where + "--time " + std::to_string(*options.time_index) + " is past the " +
                                        std::to_string(steps) + " time steps of variable '" + var.path +
                                        "' (dimension '" + tname + "')");
    } else {
      lay.time_index = static_cast<std::size_t>(*options.time_index);
    }
  } else if (options.time_index) {
    return brickfmt::invalid_argument(where + "--time given, but variable '" + var.path +
                                      "' is 3-D (no time dimension)");
  }
  std::vector<std::size_t> spatial;
  for (std::size_t i = 0; i < nd; ++i) {
    if (static_cast<int>(i) != lay.time_pos) spatial.push_back(i);
  }
  // C order unless the names say otherwise: all three known (or two, the third
  // then being the one left), and no letter twice.
  std::array<int, 3> found{-1, -1, -1};
  int unknown = -1, unknowns = 0;
  bool clash = false;
  for (std::size_t s : spatial) {
    const char a = axis[s];
    const int k = a == 'X' ? 0 : a == 'Y' ? 1 : a == 'Z' ? 2 : -1;
    if (k < 0) {
      unknown = static_cast<int>(s);
      ++unknowns;
    } else if (found[static_cast<std::size_t>(k)] >= 0) {
      clash = true;
    } else {
      found[static_cast<std::size_t>(k)] = static_cast<int>(s);
    }
  }
  if (!clash && unknowns <= 1) {
    for (auto& f : found) {
      if (f < 0) f = unknown;
    }
    for (int k = 0; k < 3; ++k) lay.pos[static_cast<std::size_t>(k)] = static_cast<std::size_t>(found[k]);
    axis_note = "from dimension names / coordinate attributes";
  } else {
    lay.pos = {spatial[2], spatial[1], spatial[0]};
    axis_note = "C order (last dimension is x)";
  }
  return Status::ok();
}

}  // namespace

bool probe_netcdf(const std::string& path, std::span<const std::byte> head) {
  if (head.size() >= 4 && std::memcmp(head.data(), "CDF", 3) == 0 &&
      (head[3] == std::byte{1} || head[3] == std::byte{2} || head[3] == std::byte{5}))
    return true;
  return ends_with_ci(path, ".nc") || ends_with_ci(path, ".nc4") || ends_with_ci(path, ".cdf") ||
         ends_with_ci(path, ".netcdf");
}

OpenResult open_netcdf(const std::string& path, const ImportOptions& options) {
  const std::string where = "netCDF '" + path + "': ";
  if (options.dataset) return brickfmt::invalid_argument(where + "--dataset is for HDF5 files; use --variable");
  // A classic header is checked first: NetCDF-C trusts its counts.
  BRICKFMT_ASSIGN_OR_RETURN(std::string head, read_file_head(path, 4));
  std::optional<ClassicLayout> layout;
  if (head.rfind("CDF", 0) == 0) {
    BRICKFMT_ASSIGN_OR_RETURN(layout, check_classic_header(path));
  }
  int ncid = -1;
  const int orc = nc_open(path.c_str(), NC_NOWRITE, &ncid);
  if (orc != NC_NOERR) {
    if (orc > 0) return brickfmt::io_error("cannot open '" + path + "': " + nc_text(orc));
    return brickfmt::corrupt("'" + path + "' is not a readable netCDF file: " + nc_text(orc));
  }
  NcHandle file(ncid);
  int fmt = 0;
  if (nc_inq_format(ncid, &fmt) != NC_NOERR) fmt = 0;
  const bool classic = fmt == NC_FORMAT_CLASSIC || fmt == NC_FORMAT_64BIT_OFFSET || fmt == NC_FORMAT_CDF5;

  VarRef var;
  BRICKFMT_RETURN_IF_ERROR(pick_variable(where, ncid, options, var));
  const std::string vwhere = where + "variable '" + var.path + "': ";
  if (var.dimids.size() != 3 && var.dimids.size() != 4)
    return brickfmt::invalid_argument(vwhere + "has " + std::to_string(var.dimids.size()) +
                                      " dimensions; a volume needs 3 (or 4 with a time axis)");
  const bool unsigned_att = [&] {
    auto u = att_text(var.group, var.varid, "_Unsigned");
    return u && iequals(*u, "true");
  }();
  auto file_type = map_type(var.xtype, unsigned_att);
  if (!file_type)
    return brickfmt::unsupported(vwhere + "type " + nc_type_text(var.xtype) +
                                 " is not supported (integers and floats only)");

  Layout lay;
  lay.group = var.group;
  lay.varid = var.varid;
  lay.ndims = var.dimids.size();
  lay.file_type = *file_type;
  for (int d : var.dimids) lay.len.push_back(dim_len(var.group, d));
  std::string axis_note;
  BRICKFMT_RETURN_IF_ERROR(map_axes(where, var, options, lay, axis_note));

  brickfmt::VolumeDesc desc;
  desc.type = *file_type;
  for (int k = 0; k < 3; ++k) desc.dims[k] = lay.len[lay.pos[k]];
  BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, brickfmt::voxel_type_size(desc.type)));

  // NetCDF-C reads past the end of a truncated classic file as zeros.
  if (classic && layout && layout->checked && var.group == ncid &&
      static_cast<std::size_t>(var.varid) < layout->var_end.size() &&
      layout->var_end[static_cast<std::size_t>(var.varid)] > layout->file_size)
    return brickfmt::corrupt(vwhere + "the file is truncated: the variable's data end at byte " +
                             std::to_string(layout->var_end[static_cast<std::size_t>(var.varid)]) + ", the file has " +
                             std::to_string(layout->file_size));

  std::vector<std::string> warnings;
  auto& md = desc.metadata;
  auto set = [&](const std::string& k, std::string v) { brickfmt::set_metadata(md, k, std::move(v)); };
  set("source_format", "netcdf");
  set("source_file", base_name(path));
  set("netcdf.format", format_text(fmt));
  set("netcdf.variable", var.path);
  std::string dims_text;
  for (std::size_t i = 0; i < lay.ndims; ++i)
    dims_text += (i ? " " : "") + dim_name(var.group, var.dimids[i]) + "=" + std::to_string(lay.len[i]);
  set("netcdf.dimensions", dims_text);
  set("netcdf.axes", "x=" + dim_name(var.group, var.dimids[lay.pos[0]]) +
                         " y=" + dim_name(var.group, var.dimids[lay.pos[1]]) +
                         " z=" + dim_name(var.group, var.dimids[lay.pos[2]]) + " (" + axis_note + ")");
  set("netcdf.type", nc_type_text(var.xtype));
  if (unsigned_att) set("netcdf.unsigned", "true (_Unsigned attribute)");
  if (lay.time_pos >= 0) {
    const int tdim = var.dimids[static_cast<std::size_t>(lay.time_pos)];
    const std::string tname = dim_name(var.group, tdim);
    set("netcdf.time_dimension", tname);
    set("netcdf.time_index", std::to_string(lay.time_index));
    if (auto coord = find_coordinate(var.group, tdim, tname)) {
      double tv = 0;
      const std::size_t idx = lay.time_index;
      if (nc_get_var1_double(coord->first, coord->second, &idx, &tv) == NC_NOERR)
        set("netcdf.time_value", format_double(tv));
      if (auto u = att_text(coord->first, coord->second, "units")) set("netcdf.time_units", clip(*u));
    }
  }
  if (brickfmt::voxel_type_size(desc.type) > 1) {
    std::string order = "big";  // the classic formats are big-endian by definition
    if (!classic) {
      int e = NC_ENDIAN_NATIVE;
      if (nc_inq_var_endian(var.group, var.varid, &e) != NC_NOERR) e = NC_ENDIAN_NATIVE;
      order = e == NC_ENDIAN_BIG ? "big" : e == NC_ENDIAN_LITTLE ? "little" : (kHostBigEndian ? "big" : "little");
    }
    set("original_byte_order", order);
  }
  std::uint64_t chunk_z = 1;
  if (!classic) {
    int storage = NC_CONTIGUOUS;
    std::vector<std::size_t> chunks(lay.ndims, 0);
    if (nc_inq_var_chunking(var.group, var.varid, &storage, chunks.data()) == NC_NOERR && storage == NC_CHUNKED) {
      chunk_z = std::max<std::size_t>(1, chunks[lay.pos[2]]);
      std::string c;
      for (auto v : chunks) c += (c.empty() ? "" : " ") + std::to_string(v);
      set("netcdf.chunking", c);
    }
    int shuffle = 0, deflate = 0, level = 0;
    if (nc_inq_var_deflate(var.group, var.varid, &shuffle, &deflate, &level) == NC_NOERR && deflate)
      set("netcdf.deflate_level", std::to_string(level) + (shuffle ? " (shuffled)" : ""));
  }

  // Fill, missing and packing.
  const std::vector<double> fill = att_numbers(var.group, var.varid, "_FillValue").value_or(std::vector<double>{});
  const std::vector<double> missing =
      att_numbers(var.group, var.varid, "missing_value").value_or(std::vector<double>{});
  if (!fill.empty()) set("fill_value", format_double(fill[0]));
  if (!missing.empty()) set("missing_value", format_doubles(missing));
  for (const char* k : {"valid_min", "valid_max", "valid_range"}) {
    if (auto v = att_numbers(var.group, var.varid, k)) set(std::string("netcdf.") + k, format_doubles(*v));
  }
  nc_type scale_type = NC_NAT, offset_type = NC_NAT;
  const auto scale = att_numbers(var.group, var.varid, "scale_factor", &scale_type);
  const auto offset = att_numbers(var.group, var.varid, "add_offset", &offset_type);
  const bool packed = scale || offset;
  if (auto u = att_text(var.group, var.varid, "units")) set("units", clip(*u));
  if (packed) {
    const double s = scale ? (*scale)[0] : 1.0, o = offset ? (*offset)[0] : 0.0;
    if (options.rescale) {
      if (!std::isfinite(s) || s == 0 || !std::isfinite(o))
        return brickfmt::corrupt(vwhere + "cannot apply --rescale: scale_factor " + format_double(s) + ", add_offset " +
                                 format_double(o));
      lay.rescale.apply = true;
      lay.rescale.scale = s;
      lay.rescale.offset = o;
      lay.rescale.missing = fill;
      lay.rescale.missing.insert(lay.rescale.missing.end(), missing.begin(), missing.end());
      const bool wide = scale_type == NC_DOUBLE || offset_type == NC_DOUBLE || desc.type == VoxelType::kF64 ||
                        (!brickfmt::voxel_type_is_float(desc.type) && brickfmt::voxel_type_size(desc.type) >= 4);
      set("netcdf.packed_type", brickfmt::voxel_type_name(desc.type));
      desc.type = wide ? VoxelType::kF64 : VoxelType::kF32;
      set("rescale_applied", "scale_factor " + format_double(s) + ", add_offset " + format_double(o) +
                                 (lay.rescale.missing.empty() ? "" : "; fill and missing values stored as NaN"));
    } else {
      set("rescale_slope", format_double(s));
      set("rescale_intercept", format_double(o));
    }
  } else if (options.rescale) {
    warnings.push_back(vwhere + "--rescale: no scale_factor or add_offset; values stored as they are");
  }
  BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, desc.voxel_bytes()));

  // Geometry from coordinate variables.
  std::array<AxisGeometry, 3> axes;
  std::array<std::array<double, 3>, 3> rows{};
  bool any = false;
  std::string units_text;
  std::optional<std::string> common_unit;
  bool units_agree = true;
  for (int k = 0; k < 3; ++k) {
    const char letter = "XYZ"[k];
    const int dimid = var.dimids[lay.pos[static_cast<std::size_t>(k)]];
    axes[static_cast<std::size_t>(k)] =
        read_axis(var.group, dimid, desc.dims[static_cast<std::size_t>(k)], letter, warnings, vwhere);
    const auto& a = axes[static_cast<std::size_t>(k)];
    rows[static_cast<std::size_t>(k)][static_cast<std::size_t>(k)] = a.direction;
    if (!a.have) {
      units_agree = false;
      continue;
    }
    any = true;
    desc.origin[static_cast<std::size_t>(k)] = a.origin;
    desc.spacing[static_cast<std::size_t>(k)] = a.spacing;
    const char lower = static_cast<char>(std::tolower(letter));
    if (!a.units.empty()) units_text += (units_text.empty() ? "" : ", ") + std::string(1, lower) + ": " + a.units;
    auto u = spatial_unit(a.units);
    if (!u || (common_unit && *common_unit != *u)) units_agree = false;
    if (u) common_unit = u;
    if (!a.uniform) {
      std::vector<double> shown(a.values.begin(), a.values.begin() + static_cast<std::ptrdiff_t>(std::min(
                                                                         a.values.size(), kMaxRecordedCoordinates)));
      set(std::string("netcdf.coordinates.") + lower,
          format_doubles(shown) + (a.values.size() > shown.size() ? " ..." : ""));
    }
  }
  if (any) {
    set("origin_source", "coordinate variables");
    set("direction", format_direction(rows));
    if (!units_text.empty()) set("netcdf.coordinate_units", clip(units_text));
    if (units_agree && common_unit) set("spatial_units", *common_unit);
  }
  record_attributes(var.group, var.varid, "netcdf.attr.", md);
  record_attributes(ncid, NC_GLOBAL, "netcdf.global.", md);
  sanitize_geometry(desc);
  BRICKFMT_RETURN_IF_ERROR(apply_header_options(path, options, desc));

  const std::uint64_t slice_bytes = desc.dims[0] * desc.dims[1] * desc.voxel_bytes();
  const std::uint64_t block = choose_block_slices(slice_bytes, desc.dims[2], chunk_z);
  if (chunk_z > 1 && block % chunk_z != 0)
    warnings.push_back(vwhere + "chunks " + std::to_string(chunk_z) +
                       " slices deep are too large to read whole; each is decompressed more than once");
  auto input =
      std::make_unique<NetcdfInput>(std::move(desc), std::move(file), std::move(lay), block, std::move(warnings));
  input->set_source(path);
  return std::unique_ptr<VolumeInput>(std::move(input));
}

}  // namespace brickconv
