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
// A file from memory (MemoryFiles, a fuzzer's bytes) is opened with
// nc_open_mem, read in place; the classic header check reads the same bytes.
#include <netcdf.h>
#include <netcdf_mem.h>

#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>

#include "blocked_input.hpp"
#include "brickfmt/voxel_dispatch.hpp"
#include "data_source.hpp"
#include "hdf5_global_heaps.hpp"
#include "importer_common.hpp"
#include "importers.hpp"
#include "netcdf_classic_layout.hpp"
#include "netcdf_geometry.hpp"
#include "netcdf_objects.hpp"

namespace brickconv {
namespace {

using brickfmt::Status;
using brickfmt::VoxelType;
using namespace detail;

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

// An open file and the bytes it is read from: an in-memory file stays alive
// with it (declared first, so released after the netCDF id is closed).
struct NcFile {
  std::unique_ptr<ByteSource> source;
  std::vector<std::byte> holder;        // a source neither on disk nor in memory, read whole
  std::optional<ClassicLayout> layout;  // classic formats: the checked header's extents
  NcHandle handle{-1};
  int format = 0;
  bool classic = false;
};

class NetcdfInput final : public BlockedInput {
 public:
  NetcdfInput(brickfmt::VolumeDesc desc, NcFile file, Layout layout, std::uint64_t block_slices,
              std::vector<std::string> warnings, const std::string& path)
      : BlockedInput("netcdf", std::move(desc), block_slices, std::move(warnings), "netCDF '" + path + "'"),
        file_(std::move(file)),
        lay_(std::move(layout)) {}

 private:
  // The file's own order already puts x fastest, then y, then z (a time
  // dimension, read with count 1, may sit anywhere).
  bool identity() const { return lay_.pos[2] < lay_.pos[1] && lay_.pos[1] < lay_.pos[0]; }

  Status read_block(std::uint64_t bz, std::uint64_t bn, std::span<std::byte> dst) override {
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
      scratch_.resize(desc().dims[0] * desc().dims[1] * bn * brickfmt::voxel_type_size(lay_.file_type));
      raw = scratch_.data();
    }
    const int rc = nc_get_vara(lay_.group, lay_.varid, start.data(), count.data(), raw);
    if (rc != NC_NOERR) return block_error(bz, bn, nc_text(rc));
    if (!direct) transform(raw, dst.data(), count, bn);
    return Status::ok();
  }

  // File order (any axis order, source type) -> x fastest in the stored type.
  void transform(const std::byte* src, std::byte* dst, const std::vector<std::size_t>& count, std::uint64_t bn) {
    std::vector<std::uint64_t> stride(lay_.ndims, 1);
    for (std::size_t p = lay_.ndims - 1; p > 0; --p) stride[p - 1] = stride[p] * count[p];
    const std::uint64_t sx = stride[lay_.pos[0]], sy = stride[lay_.pos[1]], sz = stride[lay_.pos[2]];
    const std::uint64_t nx = desc().dims[0], ny = desc().dims[1];
    brickfmt::visit_voxel_type(lay_.file_type, [&](auto src_tag) {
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
      brickfmt::visit_voxel_type(desc().type, [&](auto dst_tag) {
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

  NcFile file_;
  Layout lay_;
  std::vector<std::byte> scratch_;
};

const char* format_text(int fmt) {
  static constexpr std::pair<int, const char*> kNames[] = {{NC_FORMAT_CLASSIC, "classic"},
                                                           {NC_FORMAT_64BIT_OFFSET, "64-bit offset"},
                                                           {NC_FORMAT_CDF5, "cdf5"},
                                                           {NC_FORMAT_NETCDF4, "netCDF-4"},
                                                           {NC_FORMAT_NETCDF4_CLASSIC, "netCDF-4 classic model"}};
  for (const auto& [f, name] : kNames) {
    if (f == fmt) return name;
  }
  return "unknown";
}

// A classic header is checked first (NetCDF-C trusts its counts), a netCDF-4 file's
// global heaps likewise (HDF5 1.10 trusts them, hdf5_global_heaps.hpp); a disk file
// is opened by its path, any other source in place with nc_open_mem.
brickfmt::Result<NcFile> open_file(const InputFiles& files, const std::string& path) {
  NcFile f;
  BRICKFMT_ASSIGN_OR_RETURN(f.source, files.open(path));
  BRICKFMT_ASSIGN_OR_RETURN(std::string head, read_head(*f.source, 4));
  if (head.rfind("CDF", 0) == 0) {
    BRICKFMT_ASSIGN_OR_RETURN(f.layout, check_classic_header(*f.source));
  } else {  // netCDF-4: an HDF5 file
    BRICKFMT_RETURN_IF_ERROR(check_global_heaps(*f.source, "netCDF '" + path + "'"));
  }
  int ncid = -1;
  int orc = NC_NOERR;
  if (const std::string* on_disk = f.source->disk_path()) {
    orc = nc_open(on_disk->c_str(), NC_NOWRITE, &ncid);
  } else {
    BRICKFMT_ASSIGN_OR_RETURN(std::span<const std::byte> bytes, whole_contents(*f.source, f.holder, kMaxVolumeBytes));
    // NC_NOWRITE: NetCDF-C reads the memory in place and never writes to it.
    orc = nc_open_mem(path.c_str(), NC_NOWRITE, bytes.size(), const_cast<std::byte*>(bytes.data()), &ncid);
  }
  if (orc != NC_NOERR) {
    if (orc > 0) return brickfmt::io_error("cannot open '" + path + "': " + nc_text(orc));
    return brickfmt::corrupt("'" + path + "' is not a readable netCDF file: " + nc_text(orc));
  }
  f.handle = NcHandle(ncid);
  if (nc_inq_format(ncid, &f.format) != NC_NOERR) f.format = 0;
  f.classic = f.format == NC_FORMAT_CLASSIC || f.format == NC_FORMAT_64BIT_OFFSET || f.format == NC_FORMAT_CDF5;
  return f;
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

// A 4-D variable's time dimension: the one whose coordinate says "T", else the
// unlimited one, else the first.
int find_time_axis(const VarRef& var, const std::vector<char>& axis) {
  for (std::size_t i = 0; i < axis.size(); ++i) {
    if (axis[i] == 'T') return static_cast<int>(i);
  }
  int nu = 0;
  if (nc_inq_unlimdims(var.group, &nu, nullptr) == NC_NOERR && nu > 0 && nu <= 1024) {
    std::vector<int> unlim(static_cast<std::size_t>(nu));
    if (nc_inq_unlimdims(var.group, &nu, unlim.data()) == NC_NOERR) {
      for (std::size_t i = 0; i < var.dimids.size(); ++i) {
        for (int u : unlim) {
          if (u == var.dimids[i]) return static_cast<int>(i);
        }
      }
    }
  }
  return 0;
}

// The step --time picks (needed when there are several).
Status choose_time_step(const std::string& where, const VarRef& var, const ImportOptions& options, Layout& lay) {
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
  return Status::ok();
}

// x, y and z among the spatial dimensions: C order unless the names say
// otherwise (all three known, or two, the third then being the one left; no
// letter twice). Returns how they were found.
std::string map_spatial_axes(const std::vector<char>& axis, const std::vector<std::size_t>& spatial, Layout& lay) {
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
  if (clash || unknowns > 1) {
    lay.pos = {spatial[2], spatial[1], spatial[0]};
    return "C order (last dimension is x)";
  }
  for (auto& f : found) {
    if (f < 0) f = unknown;
  }
  for (int k = 0; k < 3; ++k) lay.pos[static_cast<std::size_t>(k)] = static_cast<std::size_t>(found[k]);
  return "from dimension names / coordinate attributes";
}

// Which file dimension is time (4-D) and which are x, y, z.
Status map_axes(const std::string& where, const VarRef& var, const ImportOptions& options, Layout& lay,
                std::string& axis_note) {
  const std::size_t nd = var.dimids.size();
  std::vector<char> axis(nd);
  for (std::size_t i = 0; i < nd; ++i) axis[i] = axis_of(var.group, var.dimids[i]);
  lay.time_pos = -1;
  if (nd == 4) {
    lay.time_pos = find_time_axis(var, axis);
    BRICKFMT_RETURN_IF_ERROR(choose_time_step(where, var, options, lay));
  } else if (options.time_index) {
    return brickfmt::invalid_argument(where + "--time given, but variable '" + var.path +
                                      "' is 3-D (no time dimension)");
  }
  std::vector<std::size_t> spatial;
  for (std::size_t i = 0; i < nd; ++i) {
    if (static_cast<int>(i) != lay.time_pos) spatial.push_back(i);
  }
  axis_note = map_spatial_axes(axis, spatial, lay);
  return Status::ok();
}

// The variable to convert, a numeric 3-D or 4-D one, and how its dimensions map.
brickfmt::Result<Layout> lay_out_variable(const std::string& where, const VarRef& var, const ImportOptions& options,
                                          bool& unsigned_att, std::string& axis_note) {
  const std::string vwhere = where + "variable '" + var.path + "': ";
  if (var.dimids.size() != 3 && var.dimids.size() != 4)
    return brickfmt::invalid_argument(vwhere + "has " + std::to_string(var.dimids.size()) +
                                      " dimensions; a volume needs 3 (or 4 with a time axis)");
  auto u = att_text(var.group, var.varid, "_Unsigned");
  unsigned_att = u && iequals(*u, "true");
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
  BRICKFMT_RETURN_IF_ERROR(map_axes(where, var, options, lay, axis_note));
  return lay;
}

// NetCDF-C reads past the end of a truncated classic file as zeros: the
// checked header says where the variable's data end.
Status check_not_truncated(const std::string& vwhere, const NcFile& file, const VarRef& var) {
  const auto v = static_cast<std::size_t>(var.varid);
  if (!file.classic || !file.layout || !file.layout->checked || var.group != file.handle.id() ||
      v >= file.layout->var_end.size() || file.layout->var_end[v] <= file.layout->file_size)
    return Status::ok();
  return brickfmt::corrupt(vwhere + "the file is truncated: the variable's data end at byte " +
                           std::to_string(file.layout->var_end[v]) + ", the file has " +
                           std::to_string(file.layout->file_size));
}

// What the variable is: its file, name, dimensions, axes, type and time step.
void record_variable(const NcFile& file, const VarRef& var, const Layout& lay, bool unsigned_att,
                     const std::string& axis_note, brickfmt::Metadata& md) {
  auto set = [&](const std::string& k, std::string v) { brickfmt::set_metadata(md, k, std::move(v)); };
  set("netcdf.format", format_text(file.format));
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
  if (lay.time_pos < 0) return;
  const int tdim = var.dimids[static_cast<std::size_t>(lay.time_pos)];
  const std::string tname = dim_name(var.group, tdim);
  set("netcdf.time_dimension", tname);
  set("netcdf.time_index", std::to_string(lay.time_index));
  if (auto coord = find_coordinate(var.group, tdim, tname)) {
    double tv = 0;
    const std::size_t idx = lay.time_index;
    if (nc_get_var1_double(coord->first, coord->second, &idx, &tv) == NC_NOERR)
      set("netcdf.time_value", format_double(tv));
    if (auto u = att_text(coord->first, coord->second, "units")) set("netcdf.time_units", clip_text(*u));
  }
}

// Byte order and chunking (netCDF-4); returns the chunks' depth in z (1: not chunked).
std::uint64_t record_storage(const NcFile& file, const VarRef& var, const Layout& lay, const brickfmt::VolumeDesc& desc,
                             brickfmt::Metadata& md) {
  auto set = [&](const std::string& k, std::string v) { brickfmt::set_metadata(md, k, std::move(v)); };
  if (brickfmt::voxel_type_size(desc.type) > 1) {
    std::string order = "big";  // the classic formats are big-endian by definition
    if (!file.classic) {
      int e = NC_ENDIAN_NATIVE;
      if (nc_inq_var_endian(var.group, var.varid, &e) != NC_NOERR) e = NC_ENDIAN_NATIVE;
      order = e == NC_ENDIAN_BIG ? "big" : e == NC_ENDIAN_LITTLE ? "little" : (kHostBigEndian ? "big" : "little");
    }
    set("original_byte_order", order);
  }
  std::uint64_t chunk_z = 1;
  if (file.classic) return chunk_z;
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
  return chunk_z;
}

// Fill, missing and packing: recorded; with --rescale, packing is applied and
// the volume stored as float32 or float64.
Status plan_packing(const std::string& vwhere, const VarRef& var, const ImportOptions& options, Layout& lay,
                    brickfmt::VolumeDesc& desc, std::vector<std::string>& warnings) {
  auto set = [&](const std::string& k, std::string v) { brickfmt::set_metadata(desc.metadata, k, std::move(v)); };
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
  if (auto u = att_text(var.group, var.varid, "units")) set("units", clip_text(*u));
  if (!scale && !offset) {
    if (options.rescale)
      warnings.push_back(vwhere + "--rescale: no scale_factor or add_offset; values stored as they are");
    return Status::ok();
  }
  const double s = scale ? (*scale)[0] : 1.0, o = offset ? (*offset)[0] : 0.0;
  if (!options.rescale) {
    set("rescale_slope", format_double(s));
    set("rescale_intercept", format_double(o));
    return Status::ok();
  }
  if (!std::isfinite(s) || s == 0 || !std::isfinite(o))
    return brickfmt::corrupt(vwhere + "cannot apply --rescale: scale_factor " + format_double(s) + ", add_offset " +
                             format_double(o));
  Rescale& r = lay.rescale;
  r.apply = true;
  r.scale = s;
  r.offset = o;
  r.missing = fill;
  r.missing.insert(r.missing.end(), missing.begin(), missing.end());
  const bool wide = scale_type == NC_DOUBLE || offset_type == NC_DOUBLE || desc.type == VoxelType::kF64 ||
                    (!brickfmt::voxel_type_is_float(desc.type) && brickfmt::voxel_type_size(desc.type) >= 4);
  set("netcdf.packed_type", brickfmt::voxel_type_name(desc.type));
  desc.type = wide ? VoxelType::kF64 : VoxelType::kF32;
  set("rescale_applied", "scale_factor " + format_double(s) + ", add_offset " + format_double(o) +
                             (r.missing.empty() ? "" : "; fill and missing values stored as NaN"));
  return Status::ok();
}

}  // namespace

bool probe_netcdf(const InputFiles&, const std::string& path, std::span<const std::byte> head) {
  if (head.size() >= 4 && std::memcmp(head.data(), "CDF", 3) == 0 &&
      (head[3] == std::byte{1} || head[3] == std::byte{2} || head[3] == std::byte{5}))
    return true;
  return ends_with_ci(path, ".nc") || ends_with_ci(path, ".nc4") || ends_with_ci(path, ".cdf") ||
         ends_with_ci(path, ".netcdf");
}

OpenResult open_netcdf(const FilesPtr& files, const std::string& path, const ImportOptions& options) {
  const std::string where = "netCDF '" + path + "': ";
  BRICKFMT_ASSIGN_OR_RETURN(NcFile file, open_file(*files, path));
  VarRef var;
  BRICKFMT_RETURN_IF_ERROR(pick_variable(where, file.handle.id(), options, var));
  const std::string vwhere = where + "variable '" + var.path + "': ";
  bool unsigned_att = false;
  std::string axis_note;
  BRICKFMT_ASSIGN_OR_RETURN(Layout lay, lay_out_variable(where, var, options, unsigned_att, axis_note));
  brickfmt::VolumeDesc desc;
  desc.type = lay.file_type;
  for (int k = 0; k < 3; ++k) desc.dims[k] = lay.len[lay.pos[k]];
  BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, brickfmt::voxel_type_size(desc.type)));
  BRICKFMT_RETURN_IF_ERROR(check_not_truncated(vwhere, file, var));

  std::vector<std::string> warnings;
  brickfmt::set_metadata(desc.metadata, "source_format", "netcdf");
  brickfmt::set_metadata(desc.metadata, "source_file", base_name(path));
  record_variable(file, var, lay, unsigned_att, axis_note, desc.metadata);
  const std::uint64_t chunk_z = record_storage(file, var, lay, desc, desc.metadata);
  BRICKFMT_RETURN_IF_ERROR(plan_packing(vwhere, var, options, lay, desc, warnings));
  BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, desc.voxel_bytes()));
  apply_coordinates(var.group, {var.dimids[lay.pos[0]], var.dimids[lay.pos[1]], var.dimids[lay.pos[2]]}, desc, warnings,
                    vwhere);
  record_attributes(var.group, var.varid, "netcdf.attr.", desc.metadata);
  record_attributes(file.handle.id(), NC_GLOBAL, "netcdf.global.", desc.metadata);
  sanitize_geometry(desc);
  BRICKFMT_RETURN_IF_ERROR(apply_header_options(path, options, desc));
  const std::uint64_t block = plan_block_slices(desc, chunk_z, vwhere, warnings);
  return std::unique_ptr<VolumeInput>(
      new NetcdfInput(std::move(desc), std::move(file), std::move(lay), block, std::move(warnings), path));
}

}  // namespace brickconv
