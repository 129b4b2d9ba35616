// MetaImage (ITK's MetaIO): "Key = Value" header lines ending with
// ElementDataFile, which is LOCAL (data follow the header: .mha), a file name,
// a LIST of files, or a %d pattern with min max step [subdim]. Element sizes
// follow MetaIO's MET_ValueTypeSize table, where MET_LONG and MET_ULONG are
// 4 bytes (ITK writes 64-bit longs as MET_LONG_LONG).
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

std::optional<VoxelType> parse_met_type(std::string_view name) {
  struct Name {
    const char* name;
    VoxelType type;
  };
  static constexpr Name kNames[] = {
      {"MET_UCHAR", VoxelType::kU8},      {"MET_CHAR", VoxelType::kI8},   {"MET_USHORT", VoxelType::kU16},
      {"MET_SHORT", VoxelType::kI16},     {"MET_UINT", VoxelType::kU32},  {"MET_INT", VoxelType::kI32},
      {"MET_ULONG", VoxelType::kU32},     {"MET_LONG", VoxelType::kI32},  {"MET_ULONG_LONG", VoxelType::kU64},
      {"MET_LONG_LONG", VoxelType::kI64}, {"MET_FLOAT", VoxelType::kF32}, {"MET_DOUBLE", VoxelType::kF64},
  };
  std::string n = to_lower(name);
  if (ends_with_ci(n, "_array")) n.resize(n.size() - 6);  // the same scalars, element arrays
  for (const Name& k : kNames) {
    if (iequals(n, k.name)) return k.type;
  }
  return std::nullopt;
}

std::optional<bool> parse_bool(std::string_view v) {
  if (iequals(v, "true") || iequals(v, "t") || v == "1") return true;
  if (iequals(v, "false") || iequals(v, "f") || v == "0") return false;
  return std::nullopt;
}

// The length of the header: through the end of the ElementDataFile line.
std::optional<std::size_t> find_header_end(std::string_view t) {
  std::size_t b = 0;
  while (b < t.size()) {
    const std::size_t e = t.find('\n', b);
    if (e == std::string_view::npos) return std::nullopt;  // maybe a partial line: read more
    const std::string_view line = trim(t.substr(b, e - b));
    if (line.size() >= 15 && iequals(line.substr(0, 15), "ElementDataFile")) return e + 1;
    b = e + 1;
  }
  return std::nullopt;
}

struct MetaHeader {
  int ndims = 0;
  std::vector<std::uint64_t> dim_size;
  std::optional<VoxelType> type;
  std::uint32_t channels = 1;
  std::vector<double> spacing, element_size, origin, matrix;
  bool msb = false, compressed = false, binary = true;
  std::optional<std::uint64_t> compressed_size;
  std::int64_t header_size = 0;
  std::string data_file;
  std::vector<std::string> list_files;
  brickfmt::Metadata metadata;
};

Status parse_header(const std::string& path, std::string_view text, MetaHeader& h) {
  const auto lines = split_lines(text);
  bool seen_data_file = false;
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const std::string_view line = trim(lines[n]);
    if (seen_data_file) {  // only a LIST's file names follow ElementDataFile
      if (!line.empty()) h.list_files.emplace_back(line);
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    const std::string where = "MetaImage header '" + path + "' line " + std::to_string(n + 1) + ": ";
    const std::size_t eq = line.find('=');
    if (eq == std::string_view::npos) return brickfmt::corrupt(where + "expected 'Key = Value'");
    const std::string key(trim(line.substr(0, eq)));
    const std::string_view value = trim(line.substr(eq + 1));
    brickfmt::set_metadata(h.metadata, "metaimage." + key, std::string(value));
    auto bad = [&](const char* what) { return brickfmt::corrupt(where + key + ": " + what); };
    auto numbers = [&](std::vector<double>& dst) -> Status {
      auto v = parse_doubles(value);
      if (!v) return bad("expected numbers");
      dst = std::move(*v);
      return Status::ok();
    };
    auto flag = [&](bool& dst) -> Status {
      auto b = parse_bool(value);
      if (!b) return bad("expected True or False");
      dst = *b;
      return Status::ok();
    };
    const std::string k = to_lower(key);
    if (k == "objecttype") {
      if (!iequals(value, "image"))
        return brickfmt::unsupported(where + "ObjectType " + std::string(value) + " is not an Image");
    } else if (k == "ndims") {
      auto v = parse_int(value);
      if (!v || *v < 1 || *v > 4) return bad("must be 1..4");
      h.ndims = static_cast<int>(*v);
    } else if (k == "dimsize") {
      if (!append_uints(value, h.dim_size)) return bad("expected positive integers");
    } else if (k == "elementtype") {
      h.type = parse_met_type(value);
      if (!h.type) return brickfmt::unsupported(where + "ElementType " + std::string(value) + " is not supported");
    } else if (k == "elementnumberofchannels") {
      auto v = parse_uint(value);
      if (!v || *v < 1 || *v > 4) return brickfmt::unsupported(where + "ElementNumberOfChannels must be 1..4");
      h.channels = static_cast<std::uint32_t>(*v);
    } else if (k == "elementspacing") {
      BRICKFMT_RETURN_IF_ERROR(numbers(h.spacing));
    } else if (k == "elementsize") {
      BRICKFMT_RETURN_IF_ERROR(numbers(h.element_size));
    } else if (k == "offset" || k == "position" || k == "origin") {
      BRICKFMT_RETURN_IF_ERROR(numbers(h.origin));
    } else if (k == "transformmatrix" || k == "rotation" || k == "orientation") {
      BRICKFMT_RETURN_IF_ERROR(numbers(h.matrix));
    } else if (k == "binarydatabyteordermsb" || k == "elementbyteordermsb") {
      BRICKFMT_RETURN_IF_ERROR(flag(h.msb));
    } else if (k == "compresseddata") {
      BRICKFMT_RETURN_IF_ERROR(flag(h.compressed));
    } else if (k == "binarydata") {
      BRICKFMT_RETURN_IF_ERROR(flag(h.binary));
    } else if (k == "compresseddatasize") {
      h.compressed_size = parse_uint(value);
      if (!h.compressed_size) return bad("expected a byte count");
    } else if (k == "headersize") {
      auto v = parse_int(value);
      if (!v || *v < -1) return bad("must be -1 or a byte count");
      h.header_size = *v;
    } else if (k == "elementdatafile") {
      h.data_file = std::string(value);
      seen_data_file = true;
    }
  }
  if (!seen_data_file) return brickfmt::corrupt("MetaImage header '" + path + "': no ElementDataFile");
  return Status::ok();
}

// Reads and parses the header; a LIST's file names follow it, so the whole
// file is then header. Sets `header_bytes` to where LOCAL data begin.
Status read_meta_header(const ByteSource& file, const std::string& path, MetaHeader& h, std::size_t& header_bytes) {
  BRICKFMT_ASSIGN_OR_RETURN(std::string text, read_header_text(file, find_header_end));
  header_bytes = text.size();
  BRICKFMT_RETURN_IF_ERROR(parse_header(path, text, h));
  const auto toks = split_ws(h.data_file);
  if (toks.empty()) return brickfmt::corrupt("MetaImage header '" + path + "': ElementDataFile is empty");
  if (toks[0] != "LIST") return Status::ok();
  BRICKFMT_ASSIGN_OR_RETURN(text, read_head(file, kMaxHeaderBytes + 1));
  if (text.size() > kMaxHeaderBytes)
    return brickfmt::corrupt("MetaImage header '" + path + "': LIST longer than the header limit");
  h = MetaHeader{};
  return parse_header(path, text, h);
}

// The fields the volume needs are there, with one value per axis.
Status check_fields(const std::string& where, const MetaHeader& h) {
  if (h.ndims == 0 || h.dim_size.empty() || !h.type)
    return brickfmt::corrupt(where + "needs NDims, DimSize and ElementType");
  const std::size_t nd = static_cast<std::size_t>(h.ndims);
  if (h.dim_size.size() != nd)
    return brickfmt::corrupt(where + "DimSize has " + std::to_string(h.dim_size.size()) + " values for NDims " +
                             std::to_string(nd));
  if (nd == 4 && h.dim_size[3] != 1)
    return brickfmt::unsupported(where + "4-D images are supported only with one time point (DimSize[3] = " +
                                 std::to_string(h.dim_size[3]) + ")");
  const std::pair<const std::vector<double>*, const char*> per_axis[] = {
      {&h.spacing, "ElementSpacing"}, {&h.element_size, "ElementSize"}, {&h.origin, "Offset"}};
  for (const auto& [v, name] : per_axis) {
    if (!v->empty() && v->size() < std::min<std::size_t>(nd, 3))
      return brickfmt::corrupt(where + name + " has " + std::to_string(v->size()) + " values for NDims " +
                               std::to_string(nd));
  }
  if (!h.matrix.empty() && h.matrix.size() != nd * nd)
    return brickfmt::corrupt(where + "TransformMatrix needs " + std::to_string(nd * nd) + " values");
  if (h.compressed && !h.binary) return brickfmt::corrupt(where + "CompressedData with BinaryData = False");
  return Status::ok();
}

brickfmt::VolumeDesc describe_volume(const MetaHeader& h) {
  const std::size_t nd = static_cast<std::size_t>(h.ndims);
  brickfmt::VolumeDesc desc;
  desc.type = *h.type;
  desc.components = h.channels;
  const std::vector<double>& spacing = h.spacing.empty() ? h.element_size : h.spacing;
  for (std::size_t i = 0; i < 3; ++i) {
    desc.dims[i] = i < nd ? h.dim_size[i] : 1;
    if (i < spacing.size() && i < nd) desc.spacing[i] = spacing[i];
    if (i < h.origin.size() && i < nd) desc.origin[i] = h.origin[i];
  }
  return desc;
}

// An optional "file dimension" token ("2" or "2D"); `fallback` when absent.
brickfmt::Result<std::size_t> file_dimension(const std::string& where, const std::vector<std::string_view>& toks,
                                             std::size_t at, std::size_t fallback) {
  if (toks.size() <= at) return fallback;
  const std::string_view t = toks[at];
  auto v = parse_uint(ends_with_ci(t, "d") ? t.substr(0, t.size() - 1) : t);
  if (!v) return brickfmt::corrupt(where + "ElementDataFile: bad file dimension '" + std::string(t) + "'");
  return static_cast<std::size_t>(*v);
}

// The data files: LOCAL, LIST [nD], pattern min max step [subdim], or one
// name; as many as the axes above the file dimension call for.
brickfmt::Result<std::vector<std::string>> data_files(const std::string& path, const MetaHeader& h) {
  const std::string where = "MetaImage header '" + path + "': ";
  const auto toks = split_ws(h.data_file);
  const std::size_t nd = static_cast<std::size_t>(h.ndims);
  std::vector<std::string> files;
  std::size_t subdim = nd;
  if (toks[0] == "LOCAL") {
    files.push_back(path);
  } else if (toks[0] == "LIST") {
    BRICKFMT_ASSIGN_OR_RETURN(subdim, file_dimension(where, toks, 1, nd - 1));
    if (h.list_files.size() > kMaxDataFiles) return brickfmt::corrupt(where + "LIST names too many files");
    for (const auto& f : h.list_files) files.push_back(resolve_beside(path, f));
  } else if (toks.size() >= 4 && toks.size() <= 5 && toks[0].find('%') != std::string_view::npos) {
    auto lo = parse_int(toks[1]), hi = parse_int(toks[2]), step = parse_int(toks[3]);
    if (!lo || !hi || !step) return brickfmt::corrupt(where + "ElementDataFile pattern needs min max step");
    BRICKFMT_ASSIGN_OR_RETURN(subdim, file_dimension(where, toks, 4, nd - 1));
    BRICKFMT_ASSIGN_OR_RETURN(files, expand_file_pattern(path, toks[0], *lo, *hi, *step));
  } else {
    files.push_back(resolve_beside(path, h.data_file));
  }
  if (files.empty()) return brickfmt::corrupt(where + "ElementDataFile names no files");
  if (subdim < 1 || subdim > nd)
    return brickfmt::corrupt(where + "file dimension " + std::to_string(subdim) + " outside 1.." + std::to_string(nd));
  std::uint64_t count = 1;
  for (std::size_t a = subdim; a < nd; ++a) count *= h.dim_size[a];
  if ((files.size() > 1 || subdim < nd) && count != files.size())
    return brickfmt::corrupt(where + "ElementDataFile names " + std::to_string(files.size()) + " files; " +
                             std::to_string(count) + " needed for " + std::to_string(subdim) + "-D files");
  return files;
}

// One compressed stream of known size (CompressedDataSize) must fit in its
// file, and locates the data of HeaderSize = -1.
Status fit_compressed_size(const InputFiles& files, const std::string& where, std::uint64_t compressed,
                           std::vector<ChunkSpec>& chunks) {
  if (chunks.size() != 1) return brickfmt::unsupported(where + "CompressedDataSize with several data files");
  ChunkSpec& c = chunks[0];
  BRICKFMT_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> f, files.open(c.path));
  const std::uint64_t size = f->size();
  if (c.at_end) {
    if (compressed > size)
      return brickfmt::corrupt(where + "CompressedDataSize " + std::to_string(compressed) + " exceeds the file's " +
                               std::to_string(size) + " bytes");
    c.file_offset = size - compressed;
    c.at_end = false;
  } else if (c.file_offset > size || size - c.file_offset < compressed) {
    return brickfmt::corrupt("'" + c.path + "' is " + std::to_string(size) + " bytes; CompressedDataSize " +
                             std::to_string(compressed) + " from byte " + std::to_string(c.file_offset) +
                             " needs more");
  }
  return Status::ok();
}

brickfmt::Result<std::vector<ChunkSpec>> data_chunks(const InputFiles& input, const std::string& path,
                                                     const MetaHeader& h, std::size_t header_bytes, Encoding enc) {
  BRICKFMT_ASSIGN_OR_RETURN(std::vector<std::string> files, data_files(path, h));
  const bool local = split_ws(h.data_file)[0] == "LOCAL";
  std::vector<ChunkSpec> chunks;
  for (auto& f : files) {
    ChunkSpec c{.path = std::move(f), .encoding = enc};
    if (h.header_size == -1) {
      c.at_end = true;
    } else if (h.header_size > 0) {
      c.file_offset = static_cast<std::uint64_t>(h.header_size);  // MetaIO seeks from the file start
    } else if (local) {
      c.file_offset = header_bytes;
    }
    chunks.push_back(std::move(c));
  }
  if (enc == Encoding::kDeflate && h.compressed_size)
    BRICKFMT_RETURN_IF_ERROR(
        fit_compressed_size(input, "MetaImage header '" + path + "': ", *h.compressed_size, chunks));
  return chunks;
}

void record_metadata(const std::string& path, MetaHeader& h, brickfmt::VolumeDesc& desc) {
  const std::size_t nd = static_cast<std::size_t>(h.ndims);
  desc.metadata = std::move(h.metadata);
  auto& md = desc.metadata;
  if (!h.matrix.empty()) {  // row i is axis i's direction (as ITK reads TransformMatrix)
    std::array<std::array<double, 3>, 3> rows{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
    for (std::size_t i = 0; i < nd && i < 3; ++i) {
      for (std::size_t j = 0; j < nd && j < 3; ++j) rows[i][j] = h.matrix[i * nd + j];
    }
    brickfmt::set_metadata(md, "direction", format_direction(rows));
  }
  if (auto* o = brickfmt::find_metadata(md, "metaimage.AnatomicalOrientation")) brickfmt::set_metadata(md, "space", *o);
  brickfmt::set_metadata(md, "source_format", "metaimage");
  brickfmt::set_metadata(md, "source_file", base_name(path));
}

}  // namespace

bool probe_metaimage(const InputFiles&, const std::string& path, std::span<const std::byte> head) {
  if (ends_with_ci(path, ".mha") || ends_with_ci(path, ".mhd")) return true;
  const std::string_view t(reinterpret_cast<const char*>(head.data()), head.size());
  // Headers written by MetaIO start with ObjectType or NDims.
  const std::string_view first = trim(t.substr(0, t.find('\n')));
  return first.starts_with("ObjectType") || first.starts_with("NDims");
}

OpenResult open_metaimage(const FilesPtr& files, const std::string& path, const ImportOptions& options) {
  BRICKFMT_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> header, files->open(path));
  MetaHeader h;
  std::size_t header_bytes = 0;
  BRICKFMT_RETURN_IF_ERROR(read_meta_header(*header, path, h, header_bytes));
  BRICKFMT_RETURN_IF_ERROR(check_fields("MetaImage header '" + path + "': ", h));
  brickfmt::VolumeDesc desc = describe_volume(h);
  BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, desc.voxel_bytes()));
  const Encoding enc = h.compressed ? Encoding::kDeflate : h.binary ? Encoding::kRaw : Encoding::kText;
  BRICKFMT_ASSIGN_OR_RETURN(std::vector<ChunkSpec> chunks, data_chunks(*files, path, h, header_bytes, enc));
  const std::uint64_t chunk_bytes = brickfmt::product(desc.dims) * desc.voxel_bytes() / chunks.size();
  std::vector<ChunkedData> data;
  BRICKFMT_ASSIGN_OR_RETURN(data.emplace_back(), ChunkedData::open(files, std::move(chunks), chunk_bytes, desc.type));

  record_metadata(path, h, desc);
  const bool binary = enc != Encoding::kText && brickfmt::voxel_type_size(desc.type) > 1;
  if (binary) brickfmt::set_metadata(desc.metadata, "original_byte_order", h.msb ? "big" : "little");
  sanitize_geometry(desc);
  BRICKFMT_RETURN_IF_ERROR(apply_header_options(path, options, desc));
  const bool swap = binary && h.msb != kHostBigEndian;
  return std::unique_ptr<VolumeInput>(new ChunkedInput("metaimage", std::move(desc), std::move(data), swap));
}

}  // namespace brickconv
