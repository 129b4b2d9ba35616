// NetCDF-C, wrapped for the netCDF importer: an id that closes itself, type
// names and mapping, attributes (text and numbers, bounded), the variables of
// a file and its groups, and what a dimension's coordinate variable says.
// Every value read from the file is bounded before it is allocated for.
//
//   NcHandle file(ncid);
//   std::vector<VarRef> vars;
//   collect_variables(ncid, "", 0, vars);
#pragma once

#include <netcdf.h>

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "brickfmt/types.hpp"

namespace brickconv::detail {

// Owns an open netCDF id; closes it on every path.
class NcHandle {
 public:
  explicit NcHandle(int id) : id_(id) {}
  NcHandle(NcHandle&& o) noexcept : id_(std::exchange(o.id_, -1)) {}
  NcHandle& operator=(NcHandle&& o) noexcept {
    if (this != &o) {
      close();
      id_ = std::exchange(o.id_, -1);
    }
    return *this;
  }
  NcHandle(const NcHandle&) = delete;
  NcHandle& operator=(const NcHandle&) = delete;
  ~NcHandle() { close(); }
  int id() const { return id_; }

 private:
  void close() {
    if (id_ >= 0) nc_close(id_);
    id_ = -1;
  }
  int id_;
};

inline std::string nc_text(int rc) { return nc_strerror(rc); }
bool is_numeric(nc_type t);
// "short", "uint64", "user-defined", ...
const char* nc_type_text(nc_type t);
// Integers and floats; an _Unsigned = "true" attribute makes signed integers unsigned.
std::optional<brickfmt::VoxelType> map_type(nc_type t, bool as_unsigned);

// A numeric attribute of variable v (or NC_GLOBAL) of 1..4096 values, as doubles.
std::optional<std::vector<double>> att_numbers(int g, int v, const char* name, nc_type* type_out = nullptr);
// A text (or string) attribute, trimmed.
std::optional<std::string> att_text(int g, int v, const char* name);
// Every attribute of variable v (or NC_GLOBAL) as metadata under `prefix`.
void record_attributes(int g, int v, const std::string& prefix, brickfmt::Metadata& md);

struct VarRef {
  int group = -1, varid = -1;
  std::string path;  // "temp", "ocean/temp"
  nc_type xtype = NC_NAT;
  std::vector<int> dimids;
  std::string error;  // set when NetCDF-C cannot describe the variable
};

std::string dim_name(int g, int dimid);
std::size_t dim_len(int g, int dimid);
// The variables of group g and its subgroups (32 deep at most), paths prefixed by `prefix`.
void collect_variables(int g, const std::string& prefix, int depth, std::vector<VarRef>& out);
// "temp (z=3, y=4, x=5; float)".
std::string describe_variable(const VarRef& r);
// The variables of 2 or more dimensions (the first 20), described.
std::string list_variables(const std::vector<VarRef>& vars);
// The 1-D coordinate variable of a dimension: same name, same dimension, found
// in the variable's group or a parent group (where netCDF-4 dimensions may live).
std::optional<std::pair<int, int>> find_coordinate(int g, int dimid, const std::string& name);
// 'X', 'Y', 'Z', 'T' or 0 (unknown), from a coordinate's attributes, then the name.
char axis_of(int g, int dimid);

}  // namespace brickconv::detail
