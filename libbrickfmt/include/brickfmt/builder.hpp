// Building a .brick file in one pass over a SlabSource with bounded memory:
// level-0 bricks are cut as slices arrive, each level feeds the next (a
// cascade), bricks are compressed in parallel and the file is assembled in
// disk order (coarse levels first, curve order within a level) at the end.
//
//   brickfmt::BuildOptions opt;
//   opt.codec = *brickfmt::parse_codec_spec("zstd:1");
//   auto report = brickfmt::build_file(source, opt, "out.brick");
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "brickfmt/codec.hpp"
#include "brickfmt/format.hpp"
#include "brickfmt/layout.hpp"
#include "brickfmt/slab_source.hpp"
#include "brickfmt/status.hpp"

namespace brickfmt {

enum class ShuffleMode : std::uint8_t {
  kAuto,  // per brick: byte-shuffle when a sample of the brick compresses better shuffled
  kOn,
  kOff,
};

struct BuildProgress {
  std::uint64_t slices_done = 0;  // level-0 slices consumed
  std::uint64_t slices_total = 0;
  std::uint64_t input_bytes_done = 0;
  std::uint64_t input_bytes_total = 0;
  std::uint64_t stored_bytes = 0;  // compressed bytes produced so far
  bool assembling = false;         // true while the final file is written
};
// Called from the building thread; return false to cancel (build_file then
// returns kCancelled and leaves no output file).
using BuildProgressCallback = std::function<bool(const BuildProgress&)>;

// A brick shape other than the stored one whose min/max records are stored at
// conversion (spec: sub-brick statistics), for rebricked views.
struct SubBrickShape {
  Vec3u inner{32, 32, 32};  // ≤ the stored inner size per axis
  std::uint32_t ghost = 1;
  bool operator==(const SubBrickShape&) const = default;
};

struct BuildOptions {
  Vec3u brick_inner{64, 64, 64};  // 1..4096 per axis; need not be cubic or a power of two
  std::uint32_t ghost = 1;        // 0..4
  // Lossless codecs, or zfp (lossy, float data: every decoded voxel within codec.accuracy;
  // bricks zfp cannot hold — NaN/±Inf, a missed tolerance — are stored exactly with lz4).
  CodecSpec codec{CodecId::kLz4, 0};
  ShuffleMode shuffle = ShuffleMode::kAuto;
  // 8 or 16: lossy, float data only: quantise each brick to codes of this width with a
  // per-brick scale and offset, then `codec` (lossless). 0 = off. Not with zfp.
  std::uint32_t quantize_bits = 0;
  Layout layout = Layout::kHilbert;
  std::uint64_t layout_seed = 0;  // for Layout::kRandom
  DownsampleFilter filter = DownsampleFilter::kMean;
  std::uint64_t memory_budget = 0;             // bytes; 0 = min(2 GiB, a quarter of physical memory)
  unsigned threads = 0;                        // 0 = all hardware threads
  bool fsync = false;                          // fsync the file before renaming it into place
  Metadata extra_metadata;                     // added to the source's metadata (converter, parameters)
  std::vector<SubBrickShape> sub_brick_stats;  // min/max tables for these small-brick shapes
  BuildProgressCallback progress;
};

struct BuildReport {
  FileDescription description;
  std::uint64_t input_bytes = 0;    // level-0 voxels × voxel bytes
  std::uint64_t payload_bytes = 0;  // all stored brick bytes
  std::uint64_t file_bytes = 0;
  std::uint64_t bricks = 0;
  std::uint64_t constant_bricks = 0;
  std::uint64_t working_bytes = 0;  // the builder's fixed buffers (windows, accumulators, scratch)
  std::uint64_t staged_in_memory = 0;
  std::uint64_t spilled_bytes = 0;  // compressed bytes that went through the spill file
  double seconds = 0;
};

// The memory the builder's fixed buffers need for this volume and these options
// (staging of compressed bricks comes on top, up to the rest of the budget).
std::uint64_t estimate_build_memory(const VolumeDesc& volume, const BuildOptions& options);
std::uint64_t default_memory_budget();

// Lossy files (zfp, quantize) record their bound in description.lossy; their per-brick
// min/max and histograms describe the decoded values.
// Errors: kInvalidArgument (options or description out of range; a lossy option on
// integer data or with sub_brick_stats), kOutOfMemory
// (the budget cannot hold the working buffers; the message says how much is
// needed), kIo, kCorrupt (from the source), kCancelled.
Result<BuildReport> build_file(SlabSource& source, const BuildOptions& options, const std::string& output_path);

}  // namespace brickfmt
