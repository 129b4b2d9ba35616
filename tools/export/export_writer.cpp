#include "export_writer.hpp"

#include <fcntl.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <map>

#include "http/gzip_codec.hpp"
#include "views/precomputed_view.hpp"
#include "views/zarr_view.hpp"

namespace brickexport {

using namespace brickfmt;
using namespace brickserve;

std::uint64_t bytes_per_brick_in_flight(const Reader& reader) {
  const FileDescription& d = reader.description();
  const std::uint64_t g = 2 * d.ghost;
  const std::uint64_t stored = (d.brick_inner[0] + g) * (d.brick_inner[1] + g) * (d.brick_inner[2] + g);
  const std::uint64_t inner = product(d.brick_inner);
  return (stored + 3 * inner) * d.volume.voxel_bytes();
}

namespace {

std::string dump(const nlohmann::json& j) {
  return j.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

// Produces the encoded chunks of `bricks` in parallel, `threads` at a time,
// and hands them to `sink` in order. `chunk_of` returns the raw chunk.
using ChunkFn = std::function<Result<std::string>(const Vec3u&)>;
Status for_each_chunk(const std::vector<Vec3u>& bricks, unsigned threads, int gzip_level, const ChunkFn& chunk_of,
                      const std::function<Status(std::size_t, std::string&)>& sink) {
  const std::size_t batch = std::max(1u, threads);
  std::vector<std::string> out(batch);
  std::vector<Status> status(batch);
  for (std::size_t start = 0; start < bricks.size(); start += batch) {
    const std::size_t n = std::min(batch, bricks.size() - start);
    tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
      auto c = chunk_of(bricks[start + i]);
      if (!c) {
        status[i] = c.status();
        return;
      }
      status[i] = Status::ok();
      if (gzip_level > 0) {
        auto z = gzip_compress(*c, gzip_level);
        if (!z) {
          status[i] = internal_error("zlib failed to compress a chunk");
          return;
        }
        out[i] = std::move(*z);
      } else {
        out[i] = std::move(*c);
      }
    });
    for (std::size_t i = 0; i < n; ++i) {
      BRICKFMT_RETURN_IF_ERROR(status[i]);
      BRICKFMT_RETURN_IF_ERROR(sink(start + i, out[i]));
      std::string().swap(out[i]);
    }
  }
  return Status::ok();
}

std::vector<Vec3u> level_bricks(const Reader& r, std::size_t k) {
  const Vec3u& g = r.level(k).brick_grid;
  std::vector<Vec3u> v;
  v.reserve(product(g));
  for (std::uint64_t z = 0; z < g[2]; ++z) {
    for (std::uint64_t y = 0; y < g[1]; ++y) {
      for (std::uint64_t x = 0; x < g[0]; ++x) v.push_back({x, y, z});
    }
  }
  return v;
}

struct Progress {
  const ExportOptions& options;
  std::uint64_t total = 0, done = 0, bytes = 0;
  Status step(std::uint64_t written) {
    ++done;
    bytes += written;
    if (options.progress && !options.progress(total ? double(done) / double(total) : 1.0, bytes)) {
      return cancelled("export interrupted");
    }
    return Status::ok();
  }
};

Status write_counted(brickcli::AtomicDirectory& out, const std::string& rel, std::string_view bytes, ExportSummary* s) {
  BRICKFMT_RETURN_IF_ERROR(out.write_file(rel, bytes));
  s->files++;
  s->bytes += bytes.size();
  return Status::ok();
}

// A file written front to back and then patched at its start (a shard's
// index is known only after its data): plain descriptors, close checked.
class PatchedFile {
 public:
  static Result<PatchedFile> create(const std::string& path) {
    std::error_code ec;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
    if (ec) return io_error(path + ": cannot create its directory: " + ec.message());
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return io_error(path + ": cannot create: " + std::strerror(errno));
    return PatchedFile(path, fd);
  }
  PatchedFile(PatchedFile&& o) noexcept : path_(std::move(o.path_)), fd_(o.fd_), size_(o.size_) { o.fd_ = -1; }
  ~PatchedFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  std::uint64_t size() const { return size_; }
  Status write_at(std::uint64_t offset, std::string_view bytes) {
    for (std::size_t done = 0; done < bytes.size();) {
      const ssize_t n = ::pwrite(fd_, bytes.data() + done, bytes.size() - done, static_cast<off_t>(offset + done));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return io_error(path_ + ": write failed: " + std::strerror(errno));
      done += static_cast<std::size_t>(n);
    }
    size_ = std::max<std::uint64_t>(size_, offset + bytes.size());
    return Status::ok();
  }
  Status append(std::string_view bytes) { return write_at(size_, bytes); }
  Status close() {
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) return io_error(path_ + ": close failed: " + std::strerror(errno));
    return Status::ok();
  }

 private:
  PatchedFile(std::string path, int fd) : path_(std::move(path)), fd_(fd) {}
  std::string path_;
  int fd_;
  std::uint64_t size_ = 0;
};

// One shard file, streamed: a zeroed index, the chunk data (in minishard then
// chunk-id order), the minishard indices; then the index is written in place.
// Memory: the batch of chunks in flight and 24 bytes per chunk of the shard.
Status write_shard(const ShardingSpec& spec, std::vector<std::pair<std::uint64_t, Vec3u>> chunks,
                   const ExportOptions& options, const ChunkFn& chunk_of, const std::string& rel,
                   brickcli::AtomicDirectory& out, ExportSummary* summary, Progress& progress) {
  std::sort(chunks.begin(), chunks.end(), [&](const auto& a, const auto& b) {
    const auto ma = spec.minishard_of(a.first), mb = spec.minishard_of(b.first);
    return ma != mb ? ma < mb : a.first < b.first;
  });
  const std::uint64_t minishards = std::uint64_t{1} << spec.minishard_bits;
  const std::uint64_t index_bytes = minishards * 16;
  std::vector<Vec3u> bricks;
  for (const auto& c : chunks) bricks.push_back(c.second);
  BRICKFMT_ASSIGN_OR_RETURN(PatchedFile file, PatchedFile::create(out.path() + "/" + rel));
  BRICKFMT_RETURN_IF_ERROR(file.append(std::string(index_bytes, '\0')));
  std::vector<std::vector<ShardEntry>> entries(minishards);
  if (Status st = for_each_chunk(bricks, options.threads, spec.gzip_data ? options.gzip_level : 0, chunk_of,
                                 [&](std::size_t i, std::string& bytes) -> Status {
                                   entries[spec.minishard_of(chunks[i].first)].push_back(
                                       {chunks[i].first, file.size() - index_bytes, bytes.size()});
                                   BRICKFMT_RETURN_IF_ERROR(file.append(bytes));
                                   return progress.step(bytes.size());
                                 });
      !st) {
    return st;
  }
  std::string index(index_bytes, '\0');
  for (std::uint64_t m = 0; m < minishards; ++m) {
    std::uint64_t range[2] = {file.size() - index_bytes, file.size() - index_bytes};
    if (!entries[m].empty()) {
      std::string mi = encode_minishard_index(entries[m]);
      if (spec.gzip_minishard_index) {
        auto z = gzip_compress(mi, std::max(1, options.gzip_level));
        if (!z) return internal_error("zlib failed to compress a minishard index");
        mi = std::move(*z);
      }
      BRICKFMT_RETURN_IF_ERROR(file.append(mi));
      range[1] = file.size() - index_bytes;
    }
    std::memcpy(index.data() + m * 16, range, 16);
  }
  BRICKFMT_RETURN_IF_ERROR(file.write_at(0, index));
  summary->files++;
  summary->bytes += file.size();
  return file.close();
}

Status export_precomputed(BrickCache& cache, const ExportOptions& options, brickcli::AtomicDirectory& out,
                          ExportSummary* summary, Progress& progress) {
  const Reader& r = cache.reader();
  const PrecomputedView view(r);
  summary->warnings = view.warnings();
  std::vector<ShardingSpec> specs;
  if (options.sharded) {
    for (std::size_t k = 0; k < r.level_count(); ++k) {
      const Vec3u& grid = r.level(k).brick_grid;
      ShardingSpec s = choose_sharding(grid);
      if (options.shard_bits >= 0) s.shard_bits = options.shard_bits;
      if (options.minishard_bits >= 0) s.minishard_bits = options.minishard_bits;
      if (options.preshift_bits >= 0) s.preshift_bits = options.preshift_bits;
      s.hash = options.hash;
      s.gzip_data = s.gzip_minishard_index = options.gzip_level > 0;
      specs.push_back(s);
      summary->sharding.push_back(s.to_json());
    }
  }
  BRICKFMT_RETURN_IF_ERROR(write_counted(out, "info", dump(view.info(specs)), summary));
  for (std::size_t k = 0; k < r.level_count(); ++k) {
    const std::string key = PrecomputedView::scale_key(k);
    const ChunkFn chunk_of = [&](const Vec3u& p) { return view.chunk(cache, k, p); };
    const std::vector<Vec3u> bricks = level_bricks(r, k);
    if (!options.sharded) {
      if (Status st = for_each_chunk(bricks, options.threads, 0, chunk_of,
                                     [&](std::size_t i, std::string& b) {
                                       BRICKFMT_RETURN_IF_ERROR(
                                           write_counted(out, key + "/" + view.chunk_name(k, bricks[i]), b, summary));
                                       summary->chunks++;
                                       return progress.step(b.size());
                                     });
          !st) {
        return st;
      }
      continue;
    }
    const ShardingSpec& spec = specs[k];
    std::map<std::uint64_t, std::vector<std::pair<std::uint64_t, Vec3u>>> shards;
    for (const Vec3u& p : bricks) {
      const std::uint64_t id = compressed_morton_code(p, r.level(k).brick_grid);
      shards[spec.shard_of(id)].emplace_back(id, p);
    }
    for (auto& [shard, chunks] : shards) {
      summary->chunks += chunks.size();
      BRICKFMT_RETURN_IF_ERROR(write_shard(spec, std::move(chunks), options, chunk_of,
                                           key + "/" + spec.shard_file_name(shard), out, summary, progress));
    }
  }
  return Status::ok();
}

Status export_zarr(BrickCache& cache, const std::string& name, const ExportOptions& options,
                   brickcli::AtomicDirectory& out, ExportSummary* summary, Progress& progress) {
  const Reader& r = cache.reader();
  const ZarrView view(r, name);
  const ZarrCompressor compressor = options.gzip_level > 0 ? ZarrCompressor::kGzip : ZarrCompressor::kNone;
  BRICKFMT_RETURN_IF_ERROR(write_counted(out, ".zgroup", dump(view.zgroup()), summary));
  BRICKFMT_RETURN_IF_ERROR(write_counted(out, ".zattrs", dump(view.zattrs()), summary));
  for (std::size_t k = 0; k < r.level_count(); ++k) {
    const std::string key = std::to_string(k);
    BRICKFMT_RETURN_IF_ERROR(
        write_counted(out, key + "/.zarray", dump(view.zarray(k, compressor, options.gzip_level)), summary));
    BRICKFMT_RETURN_IF_ERROR(write_counted(out, key + "/.zattrs", dump(view.array_zattrs()), summary));
    const std::vector<Vec3u> bricks = level_bricks(r, k);
    const ChunkFn chunk_of = [&](const Vec3u& p) { return view.chunk(cache, k, p); };
    if (Status st = for_each_chunk(bricks, options.threads, options.gzip_level, chunk_of,
                                   [&](std::size_t i, std::string& b) {
                                     BRICKFMT_RETURN_IF_ERROR(
                                         write_counted(out, key + "/" + view.chunk_key(bricks[i]), b, summary));
                                     summary->chunks++;
                                     return progress.step(b.size());
                                   });
        !st) {
      return st;
    }
  }
  return Status::ok();
}

}  // namespace

Status export_tree(BrickCache& cache, const std::string& name, const ExportOptions& options,
                   brickcli::AtomicDirectory& out, ExportSummary* summary) {
  Progress progress{options};
  for (std::size_t k = 0; k < cache.reader().level_count(); ++k)
    progress.total += product(cache.reader().level(k).brick_grid);
  if (options.format == ExportOptions::Format::kPrecomputed) {
    return export_precomputed(cache, options, out, summary, progress);
  }
  return export_zarr(cache, name, options, out, summary, progress);
}

}  // namespace brickexport
