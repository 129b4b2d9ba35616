#include "brickfmt/reader.hpp"

#include <cstring>

#include "codec/checksum.hpp"
#include "codec/payload.hpp"
#include "core/api_errors.hpp"
#include "format/index_codec.hpp"

namespace brickfmt {

struct Reader::Impl {
  std::unique_ptr<RandomAccessFile> file;
  detail::Superblock superblock;
  detail::IndexContents index;

  std::string brick_name(std::size_t k, const Vec3u& p) const {
    return file->name() + ": level " + std::to_string(k) + " brick (" + std::to_string(p[0]) + "," +
           std::to_string(p[1]) + "," + std::to_string(p[2]) + ")";
  }
};

Reader::Reader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Reader::Reader(Reader&&) noexcept = default;
Reader& Reader::operator=(Reader&&) noexcept = default;
Reader::~Reader() = default;

Result<Reader> Reader::open(const std::string& path) try {
  BRICKFMT_ASSIGN_OR_RETURN(auto file, open_random_access_file(path));
  return open(std::move(file));
} catch (...) {
  return detail::status_from_exception("Reader::open");
}

Result<Reader> Reader::open(std::unique_ptr<RandomAccessFile> file) try {
  if (!file) return invalid_argument("Reader::open: no file (null RandomAccessFile)");
  auto impl = std::make_unique<Impl>();
  const std::string name = file->name();
  std::array<std::byte, detail::kSuperblockBytes> head{};
  const std::uint64_t size = file->size();
  if (size < head.size()) return corrupt(name + ": " + std::to_string(size) + " bytes is too short for a .brick file");
  BRICKFMT_RETURN_IF_ERROR(file->read_at(0, head));
  auto sb = detail::decode_superblock(head, size);
  if (!sb) return sb.status().with_context(name + ": ");
  std::vector<std::byte> index_bytes(sb->index_bytes);
  BRICKFMT_RETURN_IF_ERROR(file->read_at(sb->index_offset, index_bytes));
  auto index = detail::decode_index(index_bytes, *sb);
  if (!index) return index.status().with_context(name + ": ");
  impl->file = std::move(file);
  impl->superblock = *sb;
  impl->index = std::move(index).value();
  return Reader(std::move(impl));
} catch (...) {
  return detail::status_from_exception("Reader::open");
}

const FileDescription& Reader::description() const { return impl_->index.desc; }
std::size_t Reader::level_count() const { return impl_->index.desc.levels.size(); }
const LevelGeometry& Reader::level(std::size_t k) const {
  detail::check_precondition(k < level_count(), "Reader::level", "level index outside the file");
  return impl_->index.desc.levels[k];
}
std::span<const SubBrickStats> Reader::sub_brick_stats() const { return impl_->index.sub_brick_stats; }

const SubBrickStats* Reader::find_sub_brick_stats(const Vec3u& inner, std::uint32_t ghost) const {
  for (const SubBrickStats& s : impl_->index.sub_brick_stats) {
    if (s.inner == inner && s.ghost == ghost) return &s;
  }
  return nullptr;
}

std::uint64_t Reader::file_bytes() const { return impl_->superblock.file_bytes; }
std::uint64_t Reader::payload_offset() const { return impl_->superblock.payload_offset; }

std::span<const BrickRecord> Reader::bricks(std::size_t k) const {
  const auto& idx = impl_->index;
  detail::check_precondition(k < level_count(), "Reader::bricks", "level index outside the file");
  return std::span<const BrickRecord>(idx.records)
      .subspan(idx.level_first_record[k], product(idx.desc.levels[k].brick_grid));
}

const BrickRecord& Reader::brick(std::size_t k, const Vec3u& p) const {
  const Vec3u& g = level(k).brick_grid;
  detail::check_precondition(p[0] < g[0] && p[1] < g[1] && p[2] < g[2], "Reader::brick",
                             "brick position outside the level's grid");
  return bricks(k)[(p[2] * g[1] + p[1]) * g[0] + p[0]];
}

const LevelHistogram& Reader::histogram(std::size_t k, std::uint32_t c) const {
  detail::check_precondition(k < level_count() && c < description().volume.components, "Reader::histogram",
                             "level or component outside the file");
  return impl_->index.histograms[k][c];
}

Vec3u Reader::brick_dims(std::size_t k, const Vec3u& pos, bool with_ghosts) const {
  const FileDescription& d = description();
  const LevelGeometry& lv = level(k);
  return with_ghosts ? brick_stored_dims(lv.dims, d.brick_inner, d.ghost, pos)
                     : brick_inner_box(lv.dims, d.brick_inner, pos).extent();
}

std::size_t Reader::brick_bytes(std::size_t k, const Vec3u& pos, bool with_ghosts) const {
  return product(brick_dims(k, pos, with_ghosts)) * description().volume.voxel_bytes();
}

namespace {
Status check_position(const Reader& r, std::size_t k, const Vec3u& pos) {
  if (k >= r.level_count()) {
    return invalid_argument("level " + std::to_string(k) + " does not exist (the file has " +
                            std::to_string(r.level_count()) + ")");
  }
  const Vec3u& g = r.level(k).brick_grid;
  if (pos[0] >= g[0] || pos[1] >= g[1] || pos[2] >= g[2]) {
    return invalid_argument("brick (" + std::to_string(pos[0]) + "," + std::to_string(pos[1]) + "," +
                            std::to_string(pos[2]) + ") is outside level " + std::to_string(k) + "'s grid " +
                            std::to_string(g[0]) + "x" + std::to_string(g[1]) + "x" + std::to_string(g[2]));
  }
  return Status::ok();
}
}  // namespace

Status Reader::read_stored_bytes(std::size_t k, const Vec3u& pos, std::vector<std::byte>* out) const try {
  BRICKFMT_RETURN_IF_ERROR(check_position(*this, k, pos));
  const BrickRecord& rec = brick(k, pos);
  out->resize(rec.stored_bytes);
  if (rec.stored_bytes == 0) return Status::ok();
  if (Status s = impl_->file->read_at(rec.offset, *out); !s) {
    return s.with_context(impl_->brick_name(k, pos) + ": reading its " + std::to_string(rec.stored_bytes) +
                          " stored bytes at offset " + std::to_string(rec.offset) + ": ");
  }
  if (detail::checksum64(*out) != rec.checksum) {
    return corrupt(impl_->brick_name(k, pos) + ": checksum mismatch in the " + std::to_string(rec.stored_bytes) +
                   " stored bytes at offset " + std::to_string(rec.offset));
  }
  return Status::ok();
} catch (...) {
  return detail::status_from_exception("Reader::read_stored_bytes");
}

Status Reader::read_brick(std::size_t k, const Vec3u& pos, std::span<std::byte> out, bool with_ghosts) const try {
  BRICKFMT_RETURN_IF_ERROR(check_position(*this, k, pos));
  const FileDescription& d = description();
  const std::size_t scalar = voxel_type_size(d.volume.type);
  const std::size_t vb = d.volume.voxel_bytes();
  if (out.size() != brick_bytes(k, pos, with_ghosts)) {
    return invalid_argument("buffer of " + std::to_string(out.size()) + " bytes for a brick of " +
                            std::to_string(brick_bytes(k, pos, with_ghosts)));
  }
  const BrickRecord& rec = brick(k, pos);
  if (rec.is_constant()) {
    std::byte voxel[32];
    for (std::uint32_t c = 0; c < d.volume.components; ++c)
      std::memcpy(voxel + c * scalar, rec.min[c].bytes.data(), scalar);
    for (std::size_t i = 0; i < out.size(); i += vb) std::memcpy(out.data() + i, voxel, vb);
    return Status::ok();
  }
  const std::size_t full = brick_bytes(k, pos, true);
  // Thread-local scratch: many threads decode at once without sharing buffers.
  thread_local std::vector<std::byte> stored, decoded;
  BRICKFMT_RETURN_IF_ERROR(read_stored_bytes(k, pos, &stored));
  std::span<std::byte> target = with_ghosts ? out : (decoded.resize(full), std::span<std::byte>(decoded));
  const detail::BrickShape shape{d.volume.type, d.volume.components, brick_dims(k, pos, true)};
  if (Status s = detail::decode_payload(shape, rec.codec, rec.filters, stored, target); !s) {
    return s.with_context(impl_->brick_name(k, pos) + ": ");
  }
  if (with_ghosts) return Status::ok();
  // Crop the ghost shell.
  const Vec3u sd = brick_dims(k, pos, true);
  const Vec3u id = brick_dims(k, pos, false);
  const std::uint64_t g = d.ghost;
  std::byte* dst = out.data();
  for (std::uint64_t z = 0; z < id[2]; ++z) {
    for (std::uint64_t y = 0; y < id[1]; ++y) {
      const std::byte* src = target.data() + (((z + g) * sd[1] + (y + g)) * sd[0] + g) * vb;
      std::memcpy(dst, src, id[0] * vb);
      dst += id[0] * vb;
    }
  }
  return Status::ok();
} catch (...) {
  return detail::status_from_exception("Reader::read_brick");
}

Status Reader::read_box(std::size_t k, const Box& box, std::span<std::byte> out) const try {
  if (k >= level_count()) return invalid_argument("level " + std::to_string(k) + " does not exist");
  const FileDescription& d = description();
  const LevelGeometry& lv = level(k);
  for (int a = 0; a < 3; ++a) {
    if (box.lo[a] >= box.hi[a] || box.hi[a] > lv.dims[a]) {
      return invalid_argument("box is empty or reaches outside level " + std::to_string(k));
    }
  }
  const std::size_t vb = d.volume.voxel_bytes();
  const Vec3u ext = box.extent();
  if (out.size() != product(ext) * vb) return invalid_argument("buffer size does not match the box");
  std::vector<std::byte> buf;
  const Vec3u& bi = d.brick_inner;
  for (std::uint64_t bz = box.lo[2] / bi[2]; bz <= (box.hi[2] - 1) / bi[2]; ++bz) {
    for (std::uint64_t by = box.lo[1] / bi[1]; by <= (box.hi[1] - 1) / bi[1]; ++by) {
      for (std::uint64_t bx = box.lo[0] / bi[0]; bx <= (box.hi[0] - 1) / bi[0]; ++bx) {
        const Vec3u pos{bx, by, bz};
        const Box inner = brick_inner_box(lv.dims, bi, pos);
        buf.resize(brick_bytes(k, pos, false));
        BRICKFMT_RETURN_IF_ERROR(read_brick(k, pos, buf, false));
        const Vec3u id = inner.extent();
        Box part;
        for (int a = 0; a < 3; ++a) {
          part.lo[a] = std::max(box.lo[a], inner.lo[a]);
          part.hi[a] = std::min(box.hi[a], inner.hi[a]);
        }
        const std::uint64_t run = (part.hi[0] - part.lo[0]) * vb;
        for (std::uint64_t z = part.lo[2]; z < part.hi[2]; ++z) {
          for (std::uint64_t y = part.lo[1]; y < part.hi[1]; ++y) {
            const std::byte* src =
                buf.data() +
                (((z - inner.lo[2]) * id[1] + (y - inner.lo[1])) * id[0] + (part.lo[0] - inner.lo[0])) * vb;
            std::byte* dst =
                out.data() + (((z - box.lo[2]) * ext[1] + (y - box.lo[1])) * ext[0] + (part.lo[0] - box.lo[0])) * vb;
            std::memcpy(dst, src, run);
          }
        }
      }
    }
  }
  return Status::ok();
} catch (...) {
  return detail::status_from_exception("Reader::read_box");
}

}  // namespace brickfmt
