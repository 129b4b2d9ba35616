#include "bench_read.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <chrono>

namespace brickbench {
namespace {

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

double resident_fraction(int fd, std::uint64_t bytes) {
  if (bytes == 0) return 0;
  void* map = ::mmap(nullptr, bytes, PROT_READ, MAP_SHARED, fd, 0);
  if (map == MAP_FAILED) return -1;
  const long page = ::sysconf(_SC_PAGESIZE);
  const std::size_t pages = (bytes + page - 1) / page;
  std::vector<unsigned char> v(pages);
  double f = -1;
  if (::mincore(map, bytes, v.data()) == 0) {
    std::size_t n = 0;
    for (unsigned char c : v) n += c & 1;
    f = double(n) / double(pages);
  }
  ::munmap(map, bytes);
  return f;
}

}  // namespace

double drop_page_cache(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  double f = -1;
  const off_t size = ::lseek(fd, 0, SEEK_END);
  if (size > 0 && ::fdatasync(fd) == 0 && ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED) == 0)
    f = resident_fraction(fd, static_cast<std::uint64_t>(size));
  ::close(fd);
  return f;
}

brickfmt::Result<ReadResult> time_reads(const brickfmt::Reader& reader, const std::string& path,
                                        const std::vector<BrickId>& bricks) {
  ReadResult r;
  r.bricks = bricks.size();
  std::vector<std::byte> stored, decoded;
  auto read_stored = [&]() -> brickfmt::Status {
    std::uint64_t total = 0;
    for (const BrickId& b : bricks) {
      BRICKFMT_RETURN_IF_ERROR(reader.read_stored_bytes(b.level, b.pos, &stored));
      total += stored.size();
    }
    r.stored_bytes = total;
    return brickfmt::Status::ok();
  };
  const double left = drop_page_cache(path);
  r.resident_after_drop = left;
  r.cold = left >= 0 && left < 0.05;
  auto t = std::chrono::steady_clock::now();
  BRICKFMT_RETURN_IF_ERROR(read_stored());
  if (r.cold) r.io_cold_ms = ms_since(t);
  t = std::chrono::steady_clock::now();
  BRICKFMT_RETURN_IF_ERROR(read_stored());
  r.io_warm_ms = ms_since(t);
  t = std::chrono::steady_clock::now();
  std::uint64_t dec = 0;
  for (const BrickId& b : bricks) {
    decoded.resize(reader.brick_bytes(b.level, b.pos, true));
    BRICKFMT_RETURN_IF_ERROR(reader.read_brick(b.level, b.pos, decoded, true));
    dec += decoded.size();
  }
  r.read_decode_ms = ms_since(t);
  r.decoded_bytes = dec;
  return r;
}

brickfmt::Result<double> decode_level0_rate(const brickfmt::Reader& reader) {
  const brickfmt::Vec3u g = reader.level(0).brick_grid;
  std::vector<std::byte> buf;
  std::uint64_t bytes = 0;
  const auto t = std::chrono::steady_clock::now();
  for (std::uint64_t z = 0; z < g[2]; ++z)
    for (std::uint64_t y = 0; y < g[1]; ++y)
      for (std::uint64_t x = 0; x < g[0]; ++x) {
        const brickfmt::Vec3u pos{x, y, z};
        buf.resize(reader.brick_bytes(0, pos, true));
        BRICKFMT_RETURN_IF_ERROR(reader.read_brick(0, pos, buf, true));
        bytes += buf.size();
      }
  const double s = ms_since(t) / 1000;
  return s > 0 ? double(bytes) / s : 0;
}

}  // namespace brickbench
