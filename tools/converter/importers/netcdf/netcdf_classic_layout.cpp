// The classic header, as in the netCDF file format specification:
//   header   = magic numrecs dim_list gatt_list var_list
//   dim_list = ABSENT | NC_DIMENSION(10) nelems [name dim_length ...]
//   att_list = ABSENT | NC_ATTRIBUTE(12) nelems [name nc_type nelems values(padded to 4) ...]
//   var_list = ABSENT | NC_VARIABLE(11) nelems [name ndims [dimid ...] vatt_list nc_type vsize begin ...]
//   ABSENT   = ZERO nelems(ZERO)
// Big-endian throughout; tags and nc_type are 4 bytes, counts 4 bytes (8 in
// CDF-5); begin is 4 bytes in CDF-1, 8 in CDF-2 and CDF-5.
#include "netcdf_classic_layout.hpp"

#include <algorithm>
#include <optional>
#include <set>
#include <utility>

#include "importer_common.hpp"

namespace brickconv::detail {
namespace {

constexpr std::uint64_t kMaxName = 256;      // NC_MAX_NAME
constexpr std::uint64_t kMaxVarDims = 1024;  // NC_MAX_VAR_DIMS
constexpr std::uint64_t kMinItemBytes = 12;  // the smallest dimension, attribute or variable entry

std::uint64_t nc_type_size(std::uint64_t t, bool cdf5) {
  switch (t) {
    case 1:
    case 2:
      return 1;  // byte, char
    case 3:
      return 2;  // short
    case 4:
    case 5:
      return 4;  // int, float
    case 6:
      return 8;  // double
    case 7:
      return cdf5 ? 1 : 0;  // ubyte
    case 8:
      return cdf5 ? 2 : 0;  // ushort
    case 9:
      return cdf5 ? 4 : 0;  // uint
    case 10:
    case 11:
      return cdf5 ? 8 : 0;  // int64, uint64
    default:
      return 0;
  }
}

// Names: 1..256 bytes of UTF-8 without control characters or '/'.
bool valid_name(std::string_view s) {
  if (s.empty() || s.size() > kMaxName) return false;
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f || c == '/') return false;
    std::size_t n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    if (n == 0 || i + n > s.size()) return false;
    for (std::size_t k = 1; k < n; ++k) {
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 2) return false;
    }
    i += n;
  }
  return true;
}

class Parser {
 public:
  Parser(const std::vector<std::byte>& b, std::uint64_t file_size, bool cdf5, const std::string& path)
      : b_(b), file_size_(file_size), cdf5_(cdf5), path_(path) {}

  bool failed() const { return !error_.empty() || beyond_; }
  bool beyond() const { return beyond_ && error_.empty(); }  // ran past what was read, not past the file
  const std::string& error() const { return error_; }
  std::uint64_t pos() const { return pos_; }

  void fail(const std::string& what) {
    if (error_.empty() && !beyond_)
      error_ = "'" + path_ + "': netCDF classic header at byte " + std::to_string(pos_) + ": " + what;
  }
  bool need(std::uint64_t n) {
    if (failed()) return false;
    if (n > file_size_ - pos_) {
      fail("needs " + std::to_string(n) + " bytes, the file ends at " + std::to_string(file_size_));
      return false;
    }
    if (n > b_.size() - pos_) {
      beyond_ = true;
      return false;
    }
    return true;
  }
  std::uint64_t be(std::size_t n) {
    if (!need(n)) return 0;
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v = (v << 8) | static_cast<std::uint8_t>(b_[pos_ + i]);
    pos_ += n;
    return v;
  }
  std::uint64_t count() {
    const std::uint64_t v = be(cdf5_ ? 8 : 4);
    if (cdf5_ && v > (std::uint64_t{1} << 62)) fail("count " + std::to_string(v) + " is negative or absurd");
    return v;
  }
  void skip_padded(std::uint64_t n) {
    const std::uint64_t padded = n > file_size_ ? n : (n + 3) / 4 * 4;
    if (need(padded)) pos_ += padded;
  }
  std::string name(const char* what) {
    const std::uint64_t n = count();
    if (failed()) return {};
    if (n == 0 || n > kMaxName) {
      fail(std::string(what) + " name of " + std::to_string(n) + " bytes (1.." + std::to_string(kMaxName) + ")");
      return {};
    }
    if (!need((n + 3) / 4 * 4)) return {};
    std::string s(reinterpret_cast<const char*>(b_.data() + pos_), n);
    pos_ += (n + 3) / 4 * 4;
    if (!valid_name(s)) fail(std::string(what) + " name is not valid UTF-8 text without control characters");
    return s;
  }
  // A list's tag and count: ABSENT (0, 0) or `tag` with a count the file can hold.
  std::uint64_t list(std::uint64_t tag, const char* what) {
    const std::uint64_t t = be(4);
    const std::uint64_t n = count();
    if (failed()) return 0;
    if (t == 0 && n == 0) return 0;
    if (t != tag) {
      fail(std::string("expected the ") + what + " list tag " + std::to_string(tag) + " or ABSENT, found tag " +
           std::to_string(t) + " count " + std::to_string(n));
      return 0;
    }
    if (n > (file_size_ - pos_) / kMinItemBytes) {
      fail(std::to_string(n) + " " + what + " entries cannot fit in the " + std::to_string(file_size_ - pos_) +
           " bytes left");
      return 0;
    }
    return n;
  }
  void attributes(const char* owner) {
    const std::uint64_t n = list(12, "attribute");
    std::set<std::string> seen;
    for (std::uint64_t i = 0; i < n && !failed(); ++i) {
      const std::string nm = name("attribute");
      if (failed()) return;
      if (!seen.insert(nm).second) return fail("attribute '" + nm + "' of " + owner + " appears twice");
      const std::uint64_t type = be(4);
      const std::uint64_t size = nc_type_size(type, cdf5_);
      if (!failed() && size == 0) return fail("attribute '" + nm + "' has unknown type " + std::to_string(type));
      const std::uint64_t elems = count();
      if (failed()) return;
      if (elems > file_size_ / size) return fail("attribute '" + nm + "' claims " + std::to_string(elems) + " values");
      skip_padded(elems * size);
    }
  }

 private:
  const std::vector<std::byte>& b_;
  std::uint64_t file_size_;
  bool cdf5_;
  const std::string& path_;
  std::uint64_t pos_ = 0;
  std::string error_;
  bool beyond_ = false;
};

struct VarLayout {
  std::vector<std::uint64_t> dimids;
  std::uint64_t elem = 0, begin = 0;
  bool record = false;
};

std::optional<std::uint64_t> mul(std::uint64_t a, std::uint64_t b) {
  if (b != 0 && a > (std::uint64_t{1} << 63) / b) return std::nullopt;
  return a * b;
}

std::uint64_t add_sat(std::uint64_t a, std::uint64_t x) { return a > UINT64_MAX - x ? UINT64_MAX : a + x; }

// The dimension list: each name once, at most one record dimension.
std::vector<std::uint64_t> parse_dimensions(Parser& p) {
  std::vector<std::uint64_t> dim_len;
  const std::uint64_t n = p.list(10, "dimension");
  std::set<std::string> seen;
  bool record_seen = false;
  for (std::uint64_t i = 0; i < n && !p.failed(); ++i) {
    const std::string nm = p.name("dimension");
    const std::uint64_t len = p.count();
    if (p.failed()) break;
    if (!seen.insert(nm).second) p.fail("dimension '" + nm + "' appears twice");
    if (len == 0 && std::exchange(record_seen, true)) p.fail("a second record (unlimited) dimension '" + nm + "'");
    dim_len.push_back(len);
  }
  return dim_len;
}

// One variable entry: its dimension ids (in range; the record one first only),
// attributes, type, and where its data begin.
VarLayout parse_variable(Parser& p, const std::vector<std::uint64_t>& dim_len, bool cdf5, int version,
                         std::set<std::string>& seen) {
  VarLayout v;
  const std::string nm = p.name("variable");
  if (!p.failed() && !seen.insert(nm).second) p.fail("variable '" + nm + "' appears twice");
  const std::uint64_t nd = p.count();
  if (!p.failed() && nd > kMaxVarDims) p.fail("variable '" + nm + "' has " + std::to_string(nd) + " dimensions");
  for (std::uint64_t d = 0; d < nd && !p.failed(); ++d) {
    const std::uint64_t id = p.count();
    if (p.failed()) break;
    if (id >= dim_len.size()) {
      p.fail("variable '" + nm + "' names dimension id " + std::to_string(id) + " of " +
             std::to_string(dim_len.size()));
    } else if (dim_len[id] == 0 && d != 0) {
      p.fail("variable '" + nm + "' has the record dimension in place " + std::to_string(d) + " (only first)");
    }
    v.dimids.push_back(id);
  }
  p.attributes(("variable '" + nm + "'").c_str());
  const std::uint64_t type = p.be(4);
  v.elem = nc_type_size(type, cdf5);
  if (!p.failed() && v.elem == 0) p.fail("variable '" + nm + "' has unknown type " + std::to_string(type));
  p.count();  // vsize: redundant, and wrong for variables over 4 GiB in CDF-2
  v.begin = p.be(version == 1 ? 4 : 8);
  v.record = !v.dimids.empty() && !p.failed() && dim_len[v.dimids[0]] == 0;
  return v;
}

// One past each variable's last byte, from the dimensions and the record count.
std::vector<std::uint64_t> variable_ends(const std::vector<VarLayout>& vars, const std::vector<std::uint64_t>& dim_len,
                                         std::uint64_t numrecs, bool streaming) {
  // Bytes of one record (record variables) or of the whole variable; UINT64_MAX past 2^63.
  auto var_bytes = [&](const VarLayout& v) {
    std::optional<std::uint64_t> n = v.elem;
    for (std::size_t d = v.record ? 1 : 0; d < v.dimids.size() && n; ++d) n = mul(*n, dim_len[v.dimids[d]]);
    return n.value_or(UINT64_MAX);
  };
  // Records hold each record variable's slice, padded to 4 bytes unless there is only one.
  const auto record_vars = std::count_if(vars.begin(), vars.end(), [](const VarLayout& x) { return x.record; });
  std::uint64_t record_size = 0;
  for (const auto& x : vars) {
    if (x.record)
      record_size = add_sat(record_size, record_vars == 1 ? var_bytes(x) : add_sat(var_bytes(x), 3) / 4 * 4);
  }
  std::vector<std::uint64_t> ends;
  for (const auto& v : vars) {
    const std::uint64_t bytes = var_bytes(v);
    if (!v.record) {
      ends.push_back(add_sat(v.begin, bytes));
    } else if (numrecs == 0 || streaming) {
      ends.push_back(v.begin);  // nothing stored yet, or a length only the file size tells
    } else {
      const auto before_last = mul(numrecs - 1, record_size);
      ends.push_back(before_last ? add_sat(add_sat(v.begin, *before_last), bytes) : UINT64_MAX);
    }
  }
  return ends;
}

}  // namespace

brickfmt::Result<ClassicLayout> check_classic_header(const ByteSource& file) {
  const std::string& path = file.name();
  ClassicLayout out;
  out.file_size = file.size();
  std::vector<std::byte> b(static_cast<std::size_t>(std::min<std::uint64_t>(file.size(), kMaxHeaderBytes)));
  BRICKFMT_RETURN_IF_ERROR(file.read_exact(0, b));
  if (b.size() < 4 || b[0] != std::byte{'C'} || b[1] != std::byte{'D'} || b[2] != std::byte{'F'})
    return brickfmt::corrupt("'" + path + "' does not start with a netCDF classic signature");
  const auto version = static_cast<int>(b[3]);
  if (version != 1 && version != 2 && version != 5)
    return brickfmt::unsupported("'" + path + "': netCDF classic version " + std::to_string(version) +
                                 " (1, 2 and 5 are defined)");
  const bool cdf5 = version == 5;
  Parser p(b, file.size(), cdf5, path);
  p.be(4);
  const std::uint64_t numrecs = cdf5 ? p.be(8) : p.be(4);
  const bool streaming = numrecs == (cdf5 ? UINT64_MAX : 0xFFFFFFFFu);
  const std::vector<std::uint64_t> dim_len = parse_dimensions(p);
  p.attributes("the file");
  std::vector<VarLayout> vars;
  std::set<std::string> seen;
  for (std::uint64_t i = 0, n = p.list(11, "variable"); i < n && !p.failed(); ++i)
    vars.push_back(parse_variable(p, dim_len, cdf5, version, seen));
  if (p.beyond()) return out;  // a header over kMaxHeaderBytes: left to NetCDF-C unchecked
  if (p.failed()) return brickfmt::corrupt(p.error());
  const std::uint64_t header_end = p.pos();
  for (std::size_t i = 0; i < vars.size(); ++i) {
    if (vars[i].begin < header_end)
      return brickfmt::corrupt("'" + path + "': netCDF variable " + std::to_string(i) + " starts at byte " +
                               std::to_string(vars[i].begin) + ", inside the " + std::to_string(header_end) +
                               "-byte header");
  }
  out.var_end = variable_ends(vars, dim_len, numrecs, streaming);
  out.checked = true;
  return out;
}

}  // namespace brickconv::detail
