// Reader::open and everything a caller reads from an open file (spec §13.3):
// every brick with and without its ghost shell, its stored bytes, boxes of the
// finest and coarsest levels, histograms and sub-brick tables — from memory,
// exactly as given and then with every checksum repaired (file_input.hpp).
// Allocations stay within brickfmt/memory_limits.hpp; a brick read without
// ghosts must be the crop of the same brick read with them.
#include <algorithm>

#include "brickfmt/memory_limits.hpp"
#include "file_input.hpp"
#include "fuzz_support.hpp"

namespace {
using namespace brickfmt;
using brickfmt_fuzz::AllocMeter;
using brickfmt_fuzz::check_error;
using brickfmt_fuzz::fail;
using brickfmt_fuzz::kMaxDecodedBytes;

// Every brick is decoded with its ghosts; the first few of each level also without them
// and as stored bytes (the same decoders again: a few suffice, and inputs stay fast).
void read_brick_both_ways(const Reader& r, std::size_t k, const Vec3u& pos, bool all_ways) {
  const std::size_t full = r.brick_bytes(k, pos, true);
  if (full > kMaxDecodedBytes) return;  // a caller's own cap (memory_limits.hpp)
  const std::uint64_t limit = brick_decode_memory_limit(r.brick(k, pos).stored_bytes, full);
  std::vector<std::byte> with(full), inner(r.brick_bytes(k, pos, false));
  AllocMeter::start();
  const Status s = r.read_brick(k, pos, with, true);
  AllocMeter::expect_at_most(limit, "read_brick");
  check_error(s, "read_brick");
  if (!all_ways) return;
  AllocMeter::start();
  const Status t = r.read_brick(k, pos, inner, false);
  AllocMeter::expect_at_most(limit, "read_brick without ghosts");
  check_error(t, "read_brick without ghosts");
  if (s.is_ok() != t.is_ok()) fail("a brick decodes with its ghosts but not without them, or the reverse");
  if (s.is_ok()) {
    const Vec3u sd = r.brick_dims(k, pos, true), id = r.brick_dims(k, pos, false);
    const std::size_t vb = r.description().volume.voxel_bytes(), g = r.description().ghost;
    for (std::size_t z = 0; z < id[2]; ++z)
      for (std::size_t y = 0; y < id[1]; ++y) {
        const std::byte* a = with.data() + (((z + g) * sd[1] + y + g) * sd[0] + g) * vb;
        const std::byte* b = inner.data() + ((z * id[1] + y) * id[0]) * vb;
        if (std::memcmp(a, b, id[0] * vb) != 0) fail("inner box differs from the crop of the stored box");
      }
  }
  std::vector<std::byte> stored;
  check_error(r.read_stored_bytes(k, pos, &stored), "read_stored_bytes");
}

void read_box_of(const Reader& r, std::size_t k) {
  const Vec3u& d = r.level(k).dims;
  Box box;
  box.lo = {d[0] / 3, d[1] / 3, d[2] / 3};
  for (int a = 0; a < 3; ++a) box.hi[a] = std::min(d[a], box.lo[a] + 9);
  if (box.voxels() * r.description().volume.voxel_bytes() > kMaxDecodedBytes) return;
  std::vector<std::byte> out(box.voxels() * r.description().volume.voxel_bytes());
  check_error(r.read_box(k, box, out), "read_box");
}

void read_everything(const std::vector<std::byte>& bytes) {
  auto file = make_memory_file(bytes);
  AllocMeter::start();
  auto r = Reader::open(std::move(file));
  AllocMeter::expect_at_most(reader_open_memory_limit(bytes.size()), "Reader::open");
  if (!r) return check_error(r.status(), "Reader::open");
  // Bricks and decoded bytes per input, so that one input stays fast (a file of many large
  // constant bricks is a few hundred bytes that decode to gigabytes, legitimately).
  std::size_t budget = 4096;
  std::uint64_t bytes_left = std::uint64_t{64} << 20;
  for (std::size_t k = 0; k < r->level_count(); ++k) {
    for (std::uint32_t c = 0; c < r->description().volume.components; ++c) (void)r->histogram(k, c);
    const Vec3u g = r->level(k).brick_grid;
    std::size_t in_level = 0;
    for (std::uint64_t z = 0; z < g[2] && budget > 0; ++z)
      for (std::uint64_t y = 0; y < g[1] && budget > 0; ++y)
        for (std::uint64_t x = 0; x < g[0] && budget > 0; ++x, --budget) {
          const std::uint64_t bytes = r->brick_bytes(k, {x, y, z}, true);
          if (bytes > bytes_left) {
            budget = 0;
            break;
          }
          bytes_left -= bytes;
          read_brick_both_ways(*r, k, {x, y, z}, in_level++ < 8);
        }
  }
  read_box_of(*r, 0);
  read_box_of(*r, r->level_count() - 1);
  for (const SubBrickStats& t : r->sub_brick_stats()) {
    if (r->find_sub_brick_stats(t.inner, t.ghost) == nullptr)
      fail("a stored sub-brick table is not found by its shape");
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  AllocMeter::install();
  std::vector<std::byte> bytes(size);
  if (size) std::memcpy(bytes.data(), data, size);
  read_everything(bytes);
  std::vector<std::byte> repaired = bytes;
  brickfmt_fuzz::repair_all_checksums(repaired);
  if (repaired != bytes) read_everything(repaired);
  return 0;
}
