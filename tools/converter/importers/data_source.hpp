// Where an importer's voxel bytes come from: byte sources (byte_source.hpp)
// read by position, zlib/gzip streams inflated forwards, ASCII numbers parsed
// forwards, and volumes split across many files. Importers describe the data
// as ChunkSpecs; ChunkedData turns them into one logical byte stream read by
// position, opening each chunk's file through the importer's InputFiles.
//
//   ChunkSpec c{.path = data_path, .encoding = Encoding::kDeflate, .file_offset = 0};
//   BRICKFMT_ASSIGN_OR_RETURN(ChunkedData data, ChunkedData::open(files, {c}, total_bytes, type));
//   BRICKFMT_RETURN_IF_ERROR(data.read(z0 * slice_bytes, out));
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "brickfmt/status.hpp"
#include "brickfmt/types.hpp"
#include "byte_source.hpp"

namespace brickconv::detail {

// Reads a text header in growing blocks until `find_end` returns the header's
// length, the source ends, or kMaxHeaderBytes pass (kCorrupt). Returns the header text.
brickfmt::Result<std::string> read_header_text(
    const ByteSource& source, const std::function<std::optional<std::size_t>(std::string_view)>& find_end);

enum class Encoding {
  kRaw,      // bytes as stored
  kDeflate,  // zlib or gzip stream (detected from its header), concatenated gzip members allowed
  kText,     // ASCII numbers separated by whitespace or commas
};

// One file's share of a volume's data.
struct ChunkSpec {
  std::string path;
  Encoding encoding = Encoding::kRaw;
  std::uint64_t file_offset = 0;   // file bytes before anything else (a header)
  std::uint64_t line_skip = 0;     // then lines skipped in the file (NRRD "line skip")
  std::uint64_t decoded_skip = 0;  // then bytes skipped of the decoded data (NRRD "byte skip")
  bool at_end = false;             // raw only: the data are the file's last bytes
};

// A stream of decoded bytes, read by position. Streams (deflate, text) read
// forwards cheaply; a position behind the last read restarts them from the
// beginning of the file (correct, slow, never needed by the builder).
class DecodedStream {
 public:
  virtual ~DecodedStream() = default;
  virtual brickfmt::Status read(std::uint64_t pos, std::span<std::byte> out) = 0;
};

// Opens one chunk holding `length` decoded bytes. Raw chunks are checked
// against the file size here, before any data are read. `text_type` says how
// kText values are converted (to native byte order).
brickfmt::Result<std::unique_ptr<DecodedStream>> open_chunk(const InputFiles& files, const ChunkSpec& spec,
                                                            std::uint64_t length, brickfmt::VoxelType text_type);

// Chunks of `chunk_bytes` decoded bytes each, concatenated into one stream.
// Only the chunk being read holds an open source.
class ChunkedData {
 public:
  // Opens every chunk once to check it (files exist; raw ones are long enough).
  static brickfmt::Result<ChunkedData> open(FilesPtr files, std::vector<ChunkSpec> chunks, std::uint64_t chunk_bytes,
                                            brickfmt::VoxelType text_type);
  // Errors: kIo, kCorrupt (short, undecodable), kInvalidArgument (past the end).
  brickfmt::Status read(std::uint64_t pos, std::span<std::byte> out);

 private:
  FilesPtr files_;
  std::vector<ChunkSpec> chunks_;
  std::uint64_t chunk_bytes_ = 0;
  brickfmt::VoxelType text_type_ = brickfmt::VoxelType::kU8;
  std::size_t current_ = 0;
  std::unique_ptr<DecodedStream> source_;  // chunk current_, or null
};

}  // namespace brickconv::detail
