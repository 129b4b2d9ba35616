// NRRD (teem's "nearly raw raster data"), per the NRRD0005 specification:
// .nrrd with the data after the header's blank line, .nhdr with the data in
// one file, a LIST of files, or a %d pattern of files. Encodings raw, gzip and
// text. A first axis of kind vector/RGB/RGBA (1..4 samples) becomes components.
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "chunked_input.hpp"
#include "data_source.hpp"
#include "importer_common.hpp"
#include "importers.hpp"

namespace brickconv {
namespace {

using brickfmt::Status;
using brickfmt::VoxelType;
using namespace detail;
using Vec = std::vector<double>;

// Every spelling the NRRD specification allows for each type, '|'-separated.
std::optional<VoxelType> parse_nrrd_type(std::string_view text) {
  static constexpr std::pair<VoxelType, std::string_view> kSpellings[] = {
      {VoxelType::kI8, "signed char|int8|int8_t"},
      {VoxelType::kU8, "uchar|unsigned char|uint8|uint8_t"},
      {VoxelType::kI16, "short|short int|signed short|signed short int|int16|int16_t"},
      {VoxelType::kU16, "ushort|unsigned short|unsigned short int|uint16|uint16_t"},
      {VoxelType::kI32, "int|signed int|int32|int32_t"},
      {VoxelType::kU32, "uint|unsigned int|uint32|uint32_t"},
      {VoxelType::kI64, "longlong|long long|long long int|signed long long|signed long long int|int64|int64_t"},
      {VoxelType::kU64, "ulonglong|unsigned long long|unsigned long long int|uint64|uint64_t"},
      {VoxelType::kF32, "float"},
      {VoxelType::kF64, "double"},
  };
  // Collapse runs of blanks so "unsigned  short" matches too.
  std::string norm;
  for (std::string_view tok : split_ws(text)) {
    if (!norm.empty()) norm += ' ';
    norm += to_lower(tok);
  }
  for (const auto& [type, names] : kSpellings) {
    for (std::size_t b = 0; b <= names.size();) {
      const std::size_t e = std::min(names.find('|', b), names.size());
      if (names.substr(b, e - b) == norm) return type;
      b = e + 1;
    }
  }
  return std::nullopt;
}

// "(1,0,0) none (0,0,2.5)" → one entry per axis, nullopt for "none".
std::optional<std::vector<std::optional<Vec>>> parse_vectors(std::string_view s) {
  std::vector<std::optional<Vec>> out;
  std::size_t i = 0;
  while (true) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    if (i == s.size()) return out;
    if (s[i] == '(') {
      const std::size_t close = s.find(')', i);
      if (close == std::string_view::npos) return std::nullopt;
      auto v = parse_doubles(s.substr(i + 1, close - i - 1));
      if (!v || v->empty()) return std::nullopt;
      out.emplace_back(std::move(*v));
      i = close + 1;
    } else if (iequals(s.substr(i, 4), "none")) {
      out.emplace_back(std::nullopt);
      i += 4;
    } else {
      return std::nullopt;
    }
  }
}

bool is_component_kind(const std::string& kind) {
  static constexpr const char* kKinds[] = {"vector",     "covariant-vector", "normal",   "point",      "list",
                                           "stub",       "scalar",           "2-vector", "3-color",    "rgb-color",
                                           "hsv-color",  "xyz-color",        "4-color",  "rgba-color", "3-vector",
                                           "3-gradient", "3-normal",         "4-vector", "quaternion", "complex"};
  for (const char* k : kKinds) {
    if (kind == k) return true;
  }
  return false;
}

// The header fields the importer acts on; everything else goes to metadata.
struct NrrdHeader {
  std::size_t header_bytes = 0;  // where attached data begin
  int dimension = 0;
  std::optional<VoxelType> type;
  std::vector<std::uint64_t> sizes;
  std::string encoding;
  std::string endian;
  Vec spacings;
  std::optional<std::vector<std::optional<Vec>>> directions;
  std::optional<Vec> origin;
  std::vector<std::string> kinds;
  std::int64_t byte_skip = 0;
  std::uint64_t line_skip = 0;
  std::string data_file;
  std::vector<std::string> list_files;  // "data file: LIST" names, as written
  brickfmt::Metadata metadata;
};

Status parse_header(const std::string& path, const std::string& text, NrrdHeader& h) {
  const auto lines = split_lines(text);
  if (lines.empty() || lines[0].size() != 8 || lines[0].substr(0, 7) != "NRRD000" ||
      !std::isdigit(static_cast<unsigned char>(lines[0][7])))
    return brickfmt::corrupt("'" + path + "' is not NRRD: the first line must be NRRD000N");
  bool in_list = false;
  for (std::size_t n = 1; n < lines.size(); ++n) {
    const std::string_view line = lines[n];
    const std::string where = "NRRD header '" + path + "' line " + std::to_string(n + 1) + ": ";
    if (line.empty()) break;
    if (in_list) {
      h.list_files.emplace_back(trim(line));
      continue;
    }
    if (line[0] == '#') continue;
    const std::size_t kv = line.find(":=");
    const std::size_t colon = line.find(": ");
    if (kv != std::string_view::npos && (colon == std::string_view::npos || kv < colon)) {
      // Free-form key:=value pairs keep their own namespace, so that a file cannot
      // set our keys (e.g. rescale_slope) by naming them.
      brickfmt::set_metadata(h.metadata, "nrrd.kv." + std::string(trim(line.substr(0, kv))),
                             std::string(line.substr(kv + 2)));
      continue;
    }
    if (colon == std::string_view::npos) return brickfmt::corrupt(where + "expected 'field: value'");
    std::string field = to_lower(trim(line.substr(0, colon)));
    if (field == "datafile") field = "data file";
    const std::string_view value = trim(line.substr(colon + 2));
    std::string key = "nrrd." + field;  // "nrrd.space_directions": keys without blanks
    std::replace(key.begin(), key.end(), ' ', '_');
    brickfmt::set_metadata(h.metadata, key, std::string(value));
    auto bad = [&](const char* what) { return brickfmt::corrupt(where + field + ": " + what); };
    if (field == "dimension") {
      auto d = parse_int(value);
      if (!d || *d < 1 || *d > 16) return bad("must be 1..16");
      h.dimension = static_cast<int>(*d);
    } else if (field == "type") {
      h.type = parse_nrrd_type(value);
      if (!h.type) {
        if (iequals(value, "block")) return brickfmt::unsupported(where + "type block is not supported");
        return bad("unknown type");
      }
    } else if (field == "sizes") {
      if (!append_uints(value, h.sizes)) return bad("expected positive integers");
    } else if (field == "encoding") {
      h.encoding = to_lower(value);
    } else if (field == "endian") {
      h.endian = to_lower(value);
      if (h.endian != "little" && h.endian != "big") return bad("must be little or big");
    } else if (field == "spacings") {
      for (std::string_view tok : split_ws(value)) {
        auto v = parse_double(tok);
        if (!v) return bad("expected numbers or nan");
        h.spacings.push_back(*v);
      }
    } else if (field == "space directions") {
      h.directions = parse_vectors(value);
      // Empty is no vector per axis (and describe_volume indexes it by axis).
      if (!h.directions || h.directions->empty()) return bad("expected (x,y,z) vectors or none");
    } else if (field == "space origin") {
      auto v = parse_vectors(value);
      if (!v || v->size() != 1 || !(*v)[0]) return bad("expected one (x,y,z) vector");
      h.origin = *(*v)[0];
    } else if (field == "kinds") {
      for (std::string_view tok : split_ws(value)) h.kinds.push_back(to_lower(tok));
    } else if (field == "byte skip") {
      auto v = parse_int(value);
      if (!v || *v < -1) return bad("must be -1 or a byte count");
      h.byte_skip = *v;
    } else if (field == "line skip") {
      auto v = parse_uint(value);
      if (!v) return bad("must be a line count");
      h.line_skip = *v;
    } else if (field == "data file") {
      h.data_file = std::string(value);
      const auto toks = split_ws(value);
      in_list = !toks.empty() && toks[0] == "LIST";
    }
  }
  return Status::ok();
}

// The data files and how much of the data each holds, from "data file".
Status locate_data(const std::string& path, const NrrdHeader& h, std::vector<std::string>& files, int& subdim) {
  const std::string where = "NRRD header '" + path + "': data file: ";
  subdim = h.dimension;
  if (h.data_file.empty()) return Status::ok();  // attached
  const auto toks = split_ws(h.data_file);
  std::optional<std::int64_t> sub;
  if (toks[0] == "LIST") {
    if (toks.size() > 2) return brickfmt::corrupt(where + "expected LIST [subdim]");
    if (toks.size() == 2 && !(sub = parse_int(toks[1]))) return brickfmt::corrupt(where + "bad subdim");
    if (h.list_files.size() > kMaxDataFiles) return brickfmt::corrupt(where + "too many files");
    for (const auto& f : h.list_files) files.push_back(resolve_beside(path, f));
    if (files.empty()) return brickfmt::corrupt(where + "LIST names no files");
  } else if (toks.size() >= 4 && toks.size() <= 5 && toks[0].find('%') != std::string_view::npos) {
    auto lo = parse_int(toks[1]), hi = parse_int(toks[2]), step = parse_int(toks[3]);
    if (!lo || !hi || !step) return brickfmt::corrupt(where + "expected <format> <min> <max> <step> [<subdim>]");
    if (toks.size() == 5 && !(sub = parse_int(toks[4]))) return brickfmt::corrupt(where + "bad subdim");
    BRICKFMT_ASSIGN_OR_RETURN(files, expand_file_pattern(path, toks[0], *lo, *hi, *step));
  } else {
    files.push_back(resolve_beside(path, h.data_file));  // one file; its name may hold blanks
    return Status::ok();
  }
  subdim = sub ? static_cast<int>(*sub) : h.dimension - 1;
  if (!sub) subdim = std::max(subdim, 1);
  if (subdim < 1 || subdim > h.dimension)
    return brickfmt::corrupt(where + "subdim " + std::to_string(subdim) + " outside 1.." + std::to_string(h.dimension));
  return Status::ok();
}

// The header's length: through the blank line that ends it.
std::optional<std::size_t> find_header_end(std::string_view t) {
  for (std::size_t p = t.find('\n'); p != std::string_view::npos; p = t.find('\n', p + 1)) {
    if (p + 1 < t.size() && t[p + 1] == '\n') return p + 2;
    if (p + 2 < t.size() && t[p + 1] == '\r' && t[p + 2] == '\n') return p + 3;
  }
  return std::nullopt;
}

// The required fields are there and every per-axis field has one entry per axis.
Status check_fields(const std::string& where, const NrrdHeader& h) {
  if (h.dimension == 0 || !h.type || h.sizes.empty() || h.encoding.empty())
    return brickfmt::corrupt(where + "needs the fields dimension, type, sizes and encoding");
  if (h.sizes.size() != static_cast<std::size_t>(h.dimension))
    return brickfmt::corrupt(where + "sizes lists " + std::to_string(h.sizes.size()) + " values for dimension " +
                             std::to_string(h.dimension));
  const std::pair<std::size_t, const char*> per_axis[] = {
      {h.spacings.size(), "spacings"},
      {h.kinds.size(), "kinds"},
      {h.directions ? h.directions->size() : 0, "space directions"}};
  for (const auto& [n, field] : per_axis) {
    if (n != 0 && n != h.sizes.size())
      return brickfmt::corrupt(where + field + " has " + std::to_string(n) + " entries, not one per axis");
  }
  return Status::ok();
}

// The volume the header describes: which axis (if any) holds the components,
// and the spatial axes' extents, spacing, origin and direction rows.
struct NrrdGeometry {
  brickfmt::VolumeDesc desc;
  std::array<std::array<double, 3>, 3> rows{};
  int direction_rows = 0;
};

brickfmt::Result<NrrdGeometry> describe_volume(const std::string& where, const NrrdHeader& h) {
  const int dim = h.dimension;
  const bool kind0 = !h.kinds.empty() && is_component_kind(h.kinds[0]);
  const bool none0 = h.directions && !(*h.directions)[0] && dim > 1 && (*h.directions)[1];
  const bool comp_axis = (dim == 4 && h.sizes[0] <= 4 && (kind0 || h.kinds.empty() || none0)) ||
                         (dim == 3 && (kind0 || none0) && h.sizes[0] <= 4);
  std::vector<int> spatial;
  for (int a = comp_axis ? 1 : 0; a < dim; ++a) spatial.push_back(a);
  if (spatial.size() == 4 && h.sizes[3] == 1) spatial.pop_back();  // 3-D plus one time point
  if (spatial.size() > 3)
    return brickfmt::unsupported(where + "a " + std::to_string(dim) +
                                 "-D array; only 1..3 spatial axes plus a first component axis of 1..4 are supported");
  NrrdGeometry g;
  brickfmt::VolumeDesc& desc = g.desc;
  desc.type = *h.type;
  desc.components = comp_axis ? static_cast<std::uint32_t>(h.sizes[0]) : 1;
  if (desc.components == 0) return brickfmt::corrupt(where + "component axis of size 0");
  for (std::size_t i = 0; i < spatial.size(); ++i) {
    const int a = spatial[i];
    desc.dims[i] = h.sizes[a];
    if (h.directions && (*h.directions)[a]) {
      const Vec& v = *(*h.directions)[a];
      double n2 = 0;
      for (std::size_t k = 0; k < v.size() && k < 3; ++k) n2 += v[k] * v[k], g.rows[i][k] = v[k];
      desc.spacing[i] = std::sqrt(n2);
      ++g.direction_rows;
    } else if (!h.spacings.empty() && std::isfinite(h.spacings[a])) {
      desc.spacing[i] = h.spacings[a];
    }
  }
  for (std::size_t i = spatial.size(); i < 3; ++i) desc.dims[i] = 1;
  if (h.origin) {
    for (std::size_t k = 0; k < 3 && k < h.origin->size(); ++k) desc.origin[k] = (*h.origin)[k];
  }
  if (g.direction_rows == 2) {  // a 2-D image in 3-space: complete the frame with the normal
    const auto& a = g.rows[0];
    const auto& b = g.rows[1];
    g.rows[2] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  }
  return g;
}

// The encoding, and that the byte order and byte skip make sense for it.
brickfmt::Result<Encoding> data_encoding(const std::string& where, const NrrdHeader& h) {
  Encoding enc;
  if (h.encoding == "raw")
    enc = Encoding::kRaw;
  else if (h.encoding == "gzip" || h.encoding == "gz")
    enc = Encoding::kDeflate;
  else if (h.encoding == "text" || h.encoding == "txt" || h.encoding == "ascii")
    enc = Encoding::kText;
  else if (h.encoding == "bzip2" || h.encoding == "bz2" || h.encoding == "hex")
    return brickfmt::unsupported(where + "encoding " + h.encoding + " is not supported (use raw, gzip or text)");
  else
    return brickfmt::corrupt(where + "unknown encoding '" + h.encoding + "'");
  if (brickfmt::voxel_type_size(*h.type) > 1 && enc != Encoding::kText && h.endian.empty())
    return brickfmt::corrupt(where + "multi-byte " + voxel_type_name(*h.type) + " data need an endian field");
  if (h.byte_skip == -1 && enc != Encoding::kRaw)
    return brickfmt::corrupt(where + "byte skip -1 is only defined for raw encoding");
  return enc;
}

// One chunk per data file (or the attached data), each skipped as the header says.
brickfmt::Result<std::vector<ChunkSpec>> data_chunks(const std::string& path, const NrrdHeader& h, Encoding enc) {
  std::vector<std::string> files;
  int subdim = h.dimension;
  BRICKFMT_RETURN_IF_ERROR(locate_data(path, h, files, subdim));
  ChunkSpec base{.path = path,
                 .encoding = enc,
                 .file_offset = 0,
                 .line_skip = h.line_skip,
                 .decoded_skip = h.byte_skip > 0 ? static_cast<std::uint64_t>(h.byte_skip) : 0,
                 .at_end = h.byte_skip == -1};
  std::vector<ChunkSpec> chunks;
  if (files.empty()) {
    base.file_offset = h.header_bytes;
    chunks.push_back(base);
    return chunks;
  }
  std::uint64_t count = 1;  // files the array's slower axes call for
  for (int a = subdim; a < h.dimension; ++a) count *= h.sizes[a];
  if (count != files.size())
    return brickfmt::corrupt("NRRD header '" + path + "': data file names " + std::to_string(files.size()) +
                             " files; sizes and subdim " + std::to_string(subdim) + " need " + std::to_string(count));
  for (auto& f : files) {
    base.path = std::move(f);
    chunks.push_back(base);
  }
  return chunks;
}

}  // namespace

bool probe_nrrd(const InputFiles&, const std::string& path, std::span<const std::byte> head) {
  const std::string_view magic(reinterpret_cast<const char*>(head.data()), std::min<std::size_t>(head.size(), 7));
  return magic == "NRRD000" || ends_with_ci(path, ".nrrd") || ends_with_ci(path, ".nhdr");
}

OpenResult open_nrrd(const FilesPtr& files, const std::string& path, const ImportOptions& options) {
  BRICKFMT_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> header, files->open(path));
  BRICKFMT_ASSIGN_OR_RETURN(std::string text, read_header_text(*header, find_header_end));
  NrrdHeader h;
  h.header_bytes = text.size();
  BRICKFMT_RETURN_IF_ERROR(parse_header(path, text, h));
  const std::string where = "NRRD header '" + path + "': ";
  BRICKFMT_RETURN_IF_ERROR(check_fields(where, h));
  BRICKFMT_ASSIGN_OR_RETURN(NrrdGeometry g, describe_volume(where, h));
  brickfmt::VolumeDesc& desc = g.desc;
  BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, desc.voxel_bytes()));
  BRICKFMT_ASSIGN_OR_RETURN(Encoding enc, data_encoding(where, h));
  BRICKFMT_ASSIGN_OR_RETURN(std::vector<ChunkSpec> chunks, data_chunks(path, h, enc));
  const std::uint64_t chunk_bytes = brickfmt::product(desc.dims) * desc.voxel_bytes() / chunks.size();
  std::vector<ChunkedData> data;
  BRICKFMT_ASSIGN_OR_RETURN(data.emplace_back(), ChunkedData::open(files, std::move(chunks), chunk_bytes, desc.type));

  desc.metadata = std::move(h.metadata);
  auto& md = desc.metadata;
  if (g.direction_rows >= 2) brickfmt::set_metadata(md, "direction", format_direction(g.rows));
  if (auto* space = brickfmt::find_metadata(md, "nrrd.space")) brickfmt::set_metadata(md, "space", *space);
  brickfmt::set_metadata(md, "source_format", "nrrd");
  brickfmt::set_metadata(md, "source_file", base_name(path));
  const bool binary = enc != Encoding::kText && brickfmt::voxel_type_size(desc.type) > 1;
  if (binary) brickfmt::set_metadata(md, "original_byte_order", h.endian);
  sanitize_geometry(desc);
  BRICKFMT_RETURN_IF_ERROR(apply_header_options(path, options, desc));
  const bool swap = binary && (h.endian == "big") != kHostBigEndian;
  return std::unique_ptr<VolumeInput>(new ChunkedInput("nrrd", std::move(desc), std::move(data), swap));
}

}  // namespace brickconv
