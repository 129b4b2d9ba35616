// Headerless voxels: everything comes from the command line.
//   brick-convert ct.raw --dims 512,512,300 --type i16 --endian big --offset 1024
// x varies fastest, then y, then z; components interleaved.
#include <cmath>

#include "chunked_input.hpp"
#include "data_source.hpp"
#include "importer_common.hpp"
#include "importers.hpp"

namespace brickconv {

using brickfmt::Status;
using namespace detail;

bool probe_raw(const InputFiles&, const std::string&, std::span<const std::byte>) {
  return false;  // any bytes are raw; chosen only by --format raw or --dims/--type
}

OpenResult open_raw(const FilesPtr& files, const std::string& path, const ImportOptions& options) {
  if (!options.dims || !options.type) {
    return brickfmt::invalid_argument("raw input '" + path + "' has no header: give " +
                                      std::string(!options.dims ? "--dims X,Y,Z" : "") +
                                      (!options.dims && !options.type ? " and " : "") +
                                      (!options.type ? "--type T (u8 i8 u16 i16 u32 i32 u64 i64 f32 f64)" : "") +
                                      ", e.g. --dims 256,256,128 --type u16");
  }
  brickfmt::VolumeDesc desc;
  desc.dims = *options.dims;
  desc.type = *options.type;
  desc.components = options.components.value_or(1);
  if (desc.components < 1 || desc.components > 4)
    return brickfmt::invalid_argument("raw input '" + path + "': --components must be 1..4, not " +
                                      std::to_string(desc.components));
  if (options.spacing) {
    for (double s : *options.spacing) {
      if (!std::isfinite(s) || s <= 0)
        return brickfmt::invalid_argument("raw input '" + path + "': --spacing values must be finite and > 0");
    }
    desc.spacing = *options.spacing;
  }
  if (Status s = check_volume_size(path, desc.dims, desc.voxel_bytes()); !s)
    return brickfmt::invalid_argument(s.message() + " (check --dims)");

  const bool big = options.big_endian.value_or(false);
  const std::uint64_t offset = options.offset.value_or(0);
  const std::uint64_t data_bytes = brickfmt::product(desc.dims) * desc.voxel_bytes();
  // Checked here rather than left to the data source so the message can name the flags.
  BRICKFMT_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> file, files->open(path));
  const std::uint64_t file_size = file->size();
  if (offset > file_size || file_size - offset < data_bytes) {
    return brickfmt::corrupt("raw input '" + path + "' is " + std::to_string(file_size) + " bytes, but " +
                             (offset ? "--offset " + std::to_string(offset) + " + " : std::string()) + "--dims " +
                             format_dims(desc.dims) + " x " + std::to_string(desc.voxel_bytes()) + "-byte voxels (" +
                             voxel_type_name(desc.type) + " x " + std::to_string(desc.components) + ") need " +
                             std::to_string(offset + data_bytes) + " bytes");
  }
  ChunkSpec chunk{.path = path, .encoding = Encoding::kRaw, .file_offset = offset};
  std::vector<ChunkedData> data;
  BRICKFMT_ASSIGN_OR_RETURN(data.emplace_back(), ChunkedData::open(files, {chunk}, data_bytes, desc.type));

  auto& md = desc.metadata;
  brickfmt::set_metadata(md, "source_format", "raw");
  brickfmt::set_metadata(md, "source_file", base_name(path));
  brickfmt::set_metadata(md, "original_byte_order", big ? "big" : "little");
  if (offset) brickfmt::set_metadata(md, "raw_header_bytes", std::to_string(offset));
  if (file_size - offset > data_bytes)
    brickfmt::set_metadata(md, "raw_trailing_bytes", std::to_string(file_size - offset - data_bytes));
  const bool swap = big != kHostBigEndian && brickfmt::voxel_type_size(desc.type) > 1;
  return std::unique_ptr<VolumeInput>(new ChunkedInput("raw", std::move(desc), std::move(data), swap));
}

}  // namespace brickconv
