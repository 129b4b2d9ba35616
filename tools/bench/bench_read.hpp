// Reading the bricks a camera path needs, I/O apart from decoding (Fig. 3.7):
// Reader::read_stored_bytes times the I/O (cold page cache when it can be
// dropped, then warm), Reader::read_brick with the bytes in the page cache
// times I/O + checksum + decode; decode = that − warm I/O. One thread.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bench_render.hpp"
#include "brickfmt/reader.hpp"

namespace brickbench {

struct ReadResult {
  std::uint64_t bricks = 0, stored_bytes = 0, decoded_bytes = 0;
  bool cold = false;               // the page cache of the file could be dropped
  double resident_after_drop = 0;  // fraction of the file's pages still cached after the drop
  double io_cold_ms = 0;           // 0 when !cold
  double io_warm_ms = 0;
  double read_decode_ms = 0;  // read_brick, warm
  double decode_ms() const { return read_decode_ms > io_warm_ms ? read_decode_ms - io_warm_ms : 0; }
};

// Drops the file's clean pages (fdatasync, then posix_fadvise DONTNEED) and
// returns the fraction still resident (mincore), or a negative value when the
// drop could not be attempted.
double drop_page_cache(const std::string& path);

brickfmt::Result<ReadResult> time_reads(const brickfmt::Reader& reader, const std::string& path,
                                        const std::vector<BrickId>& bricks);

// Decodes every level-0 brick (warm): decoded bytes per second.
brickfmt::Result<double> decode_level0_rate(const brickfmt::Reader& reader);

}  // namespace brickbench
