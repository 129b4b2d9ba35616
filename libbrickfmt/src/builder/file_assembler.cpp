#include "builder/file_assembler.hpp"

#include "brickfmt/layout.hpp"
#include "codec/checksum.hpp"

namespace brickfmt::detail {

namespace {
// What the file holds at `offset`: the superblock and index, the padding, or whose payload.
std::string part_at(const IndexContents& index, std::uint64_t offset, std::uint64_t index_end,
                    std::uint64_t payload_offset) {
  if (offset < index_end) return "the superblock and index";
  if (offset < payload_offset) return "the padding before the payloads";
  for (std::size_t k = 0; k < index.desc.levels.size(); ++k) {
    const Vec3u& g = index.desc.levels[k].brick_grid;
    for (std::uint64_t i = 0; i < product(g); ++i) {
      const BrickRecord& r = index.records[index.level_first_record[k] + i];
      if (!r.is_constant() && offset >= r.offset && offset < r.offset + r.stored_bytes) {
        return "the stored bytes of level " + std::to_string(k) + " brick (" + std::to_string(i % g[0]) + "," +
               std::to_string(i / g[0] % g[1]) + "," + std::to_string(i / g[0] / g[1]) + ")";
      }
    }
  }
  return "the brick payloads";
}
}  // namespace

Status name_write_failure(const Status& s, const OutputFile& out, const IndexContents& index) {
  if (s.is_ok() || s.code() != ErrorCode::kIo || index.records.empty()) return s;
  const std::uint64_t index_end = kSuperblockBytes + encode_index(index).size();
  const std::uint64_t payload_offset = (index_end + kPayloadAlignment - 1) / kPayloadAlignment * kPayloadAlignment;
  return s.with_context("while writing " + part_at(index, out.failed_offset(), index_end, payload_offset) + ": ");
}

Status commit_file(OutputFile& out, const IndexContents& index, bool sync) {
  return name_write_failure(out.commit(sync), out, index);
}

Result<std::uint64_t> assemble_file(OutputFile& out, IndexContents& index, const BrickStager& stager,
                                    const std::function<bool(std::uint64_t)>& keep_going) {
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
  auto named = [&](const Status& st) { return name_write_failure(st, out, index); };
  BRICKFMT_RETURN_IF_ERROR(named(out.write(super)));
  BRICKFMT_RETURN_IF_ERROR(named(out.write(index_data)));
  std::vector<std::byte> pad(payload_offset - kSuperblockBytes - index_data.size());
  BRICKFMT_RETURN_IF_ERROR(named(out.write(pad)));

  // Spilled bricks that follow each other in the spill file are copied in one call.
  std::uint64_t run_start = 0, run_length = 0;
  auto flush_run = [&]() -> Status {
    if (run_length == 0) return Status::ok();
    Status s = named(out.copy_from(stager.spill_fd(), run_start, run_length));
    run_length = 0;
    return s;
  };
  constexpr std::uint64_t kAskEvery = std::uint64_t{64} << 20;
  std::uint64_t next_ask = kAskEvery;
  for (std::uint64_t r : disk_order) {
    const BrickRecord& rec = index.records[r];
    if (rec.is_constant()) continue;
    if (rec.offset >= next_ask) {
      if (!keep_going(rec.offset)) return cancelled("cancelled while writing the file");
      next_ask = rec.offset + kAskEvery;
    }
    const BrickStager::Location loc = stager.location(r);
    if (loc.in_memory) {
      BRICKFMT_RETURN_IF_ERROR(flush_run());
      BRICKFMT_RETURN_IF_ERROR(named(out.write(std::span<const std::byte>(loc.data, loc.size))));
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
