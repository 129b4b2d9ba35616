#include "builder/file_assembler.hpp"

#include "brickfmt/layout.hpp"
#include "codec/checksum.hpp"

namespace brickfmt::detail {

Result<std::uint64_t> assemble_file(OutputFile& out, IndexContents& index, const BrickStager& stager) {
  const FileDescription& d = index.desc;
  // Disk order first: the index (with offsets) precedes the payloads.
  std::vector<std::uint64_t> disk_order;
  disk_order.reserve(index.records.size());
  for (std::size_t k = d.levels.size(); k-- > 0;) {
    for (std::uint64_t local : make_brick_order(d.layout, d.levels[k].brick_grid, d.layout_seed)) {
      disk_order.push_back(index.level_first_record[k] + local);
    }
  }
  // Offsets need the index size, which does not depend on the offsets' values.
  const std::uint64_t index_bytes = encode_index(index).size();
  const std::uint64_t payload_offset =
      (kSuperblockBytes + index_bytes + kPayloadAlignment - 1) / kPayloadAlignment * kPayloadAlignment;
  std::uint64_t cursor = payload_offset;
  for (std::uint64_t r : disk_order) {
    BrickRecord& rec = index.records[r];
    if (rec.is_constant()) continue;
    rec.offset = cursor;
    cursor += rec.stored_bytes;
  }
  const std::vector<std::byte> index_data = encode_index(index);
  Superblock sb;
  sb.index_bytes = index_data.size();
  sb.index_checksum = checksum64(index_data);
  sb.payload_offset = payload_offset;
  sb.file_bytes = cursor;
  const auto super = encode_superblock(sb);
  BRICKFMT_RETURN_IF_ERROR(out.write(super));
  BRICKFMT_RETURN_IF_ERROR(out.write(index_data));
  std::vector<std::byte> pad(payload_offset - kSuperblockBytes - index_data.size());
  BRICKFMT_RETURN_IF_ERROR(out.write(pad));

  // Spilled bricks that follow each other in the spill file are copied in one call.
  std::uint64_t run_start = 0, run_length = 0;
  auto flush_run = [&]() -> Status {
    if (run_length == 0) return Status::ok();
    Status s = out.copy_from(stager.spill_fd(), run_start, run_length);
    run_length = 0;
    return s;
  };
  for (std::uint64_t r : disk_order) {
    const BrickRecord& rec = index.records[r];
    if (rec.is_constant()) continue;
    const BrickStager::Location loc = stager.location(r);
    if (loc.in_memory) {
      BRICKFMT_RETURN_IF_ERROR(flush_run());
      BRICKFMT_RETURN_IF_ERROR(out.write(std::span<const std::byte>(loc.data, loc.size)));
    } else if (run_length > 0 && run_start + run_length == loc.spill_offset) {
      run_length += loc.size;
    } else {
      BRICKFMT_RETURN_IF_ERROR(flush_run());
      run_start = loc.spill_offset;
      run_length = loc.size;
    }
  }
  BRICKFMT_RETURN_IF_ERROR(flush_run());
  if (out.position() != sb.file_bytes) {
    return internal_error("wrote " + std::to_string(out.position()) + " bytes, planned " +
                          std::to_string(sb.file_bytes));
  }
  return sb.file_bytes;
}

}  // namespace brickfmt::detail
