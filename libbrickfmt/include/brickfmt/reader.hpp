// Reading a .brick file: open and validate, describe, list levels and bricks,
// decode any brick (with or without its ghost shell) and read any box of any
// level. Every offset and length from the file is bounds-checked before use.
// All const methods are safe to call concurrently from many threads.
//
//   BRICKFMT_ASSIGN_OR_RETURN(brickfmt::Reader r, brickfmt::Reader::open("ct.brick"));
//   std::vector<std::byte> buf(r.brick_bytes(0, {0, 0, 0}, /*with_ghosts=*/true));
//   BRICKFMT_RETURN_IF_ERROR(r.read_brick(0, {0, 0, 0}, buf, /*with_ghosts=*/true));
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "brickfmt/export.hpp"
#include "brickfmt/format.hpp"
#include "brickfmt/io.hpp"
#include "brickfmt/status.hpp"

namespace brickfmt {

class BRICKFMT_API Reader {
 public:
  // Errors: kIo, kCorrupt (the message names the byte offset or brick), kUnsupported.
  static Result<Reader> open(const std::string& path);
  static Result<Reader> open(std::unique_ptr<RandomAccessFile> file);

  Reader(Reader&&) noexcept;
  Reader& operator=(Reader&&) noexcept;
  ~Reader();

  const FileDescription& description() const;
  std::size_t level_count() const;
  const LevelGeometry& level(std::size_t k) const;
  // Bricks of level k in scanline order of the brick grid (x fastest).
  std::span<const BrickRecord> bricks(std::size_t k) const;
  const BrickRecord& brick(std::size_t k, const Vec3u& pos) const;
  const LevelHistogram& histogram(std::size_t k, std::uint32_t component) const;
  // Sub-brick statistics tables stored at conversion (format 1.1; may be empty).
  std::span<const SubBrickStats> sub_brick_stats() const;
  // The table for exactly this inner size and ghost width, or null.
  const SubBrickStats* find_sub_brick_stats(const Vec3u& inner, std::uint32_t ghost) const;
  std::uint64_t file_bytes() const;
  std::uint64_t payload_offset() const;

  // Voxels of brick `pos` with its ghost shell, or only its inner box.
  Vec3u brick_dims(std::size_t k, const Vec3u& pos, bool with_ghosts) const;
  std::size_t brick_bytes(std::size_t k, const Vec3u& pos, bool with_ghosts) const;

  // Decodes brick `pos` of level k into `out` (exactly brick_bytes()): x
  // fastest, components interleaved, little-endian. Verifies the checksum.
  // Errors: kInvalidArgument (level, position or buffer size), kIo, kCorrupt.
  Status read_brick(std::size_t k, const Vec3u& pos, std::span<std::byte> out, bool with_ghosts) const;
  // The stored bytes of a brick exactly as on disk (empty for constant bricks).
  Status read_stored_bytes(std::size_t k, const Vec3u& pos, std::vector<std::byte>* out) const;
  // Reads the voxels of `box` (inside level k) into `out` (box.voxels() × voxel bytes).
  Status read_box(std::size_t k, const Box& box, std::span<std::byte> out) const;

 private:
  struct Impl;
  explicit Reader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace brickfmt
