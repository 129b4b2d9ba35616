// Building a .brick file in one pass over a SlabSource with bounded memory:
// level-0 bricks are cut as slices arrive, each level feeds the next (a
// cascade), bricks are coded in parallel and the file is assembled in disk
// order (coarse levels first, curve order within a level) at the end.
// Describe the build (BuildOptions: every field has brick-convert's default),
// optionally resolve it for the volume (complete, checked settings), then build:
//
//   brickfmt::BuildOptions opt;
//   opt.chain.codec = *brickfmt::parse_codec_spec("zstd:1");
//   auto resolved = brickfmt::resolve_build_options(source.describe(), opt);  // optional
//   auto report = brickfmt::build_file(source, opt, "out.brick");
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "brickfmt/codec.hpp"
#include "brickfmt/export.hpp"
#include "brickfmt/format.hpp"
#include "brickfmt/layout.hpp"
#include "brickfmt/slab_source.hpp"
#include "brickfmt/status.hpp"

namespace brickfmt {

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

// The inner size of the sub-brick table the library stores by default (BuildOptions::sub_brick_stats).
inline constexpr std::uint64_t kAutoSubBrickInner = 32;

struct BuildOptions {
  Vec3u brick_inner{64, 64, 64};  // 1..4096 per axis; need not be cubic or a power of two
  std::uint32_t ghost = 1;        // 0..4
  // How every brick is coded: filters, then a codec (brickfmt/codec.hpp). Lossy chains —
  // zfp (every decoded voxel within codec.accuracy) or quantise — are for float data;
  // bricks they cannot hold (NaN/±Inf, a missed tolerance) are stored exactly.
  CodecChain chain;
  Layout layout = Layout::kHilbert;
  std::uint64_t layout_seed = 0;                          // for Layout::kRandom
  DownsampleFilter downsample = DownsampleFilter::kMean;  // how coarse levels are made
  std::uint64_t memory_budget = 0;                        // bytes; 0 = default_memory_budget()
  unsigned threads = 0;     // 0 = all hardware threads (the build runs in its own task arena)
  bool fsync = false;       // fsync the file before renaming it into place
  Metadata extra_metadata;  // added to the source's metadata (converter, parameters)
  // Min/max tables for smaller brick shapes (spec: sub-brick statistics), so that a
  // rebricked view knows its bricks' ranges without decoding. Unset: the library's rule,
  // kAutoSubBrickInner per axis (capped at the brick size) with this file's ghost when the
  // bricks are larger than that along some axis and the chain is lossless, else none —
  // measured on 1 GiB of CT-like u16 (lz4, one thread), one 32³ table costs ~7% CPU and
  // 0.06% of the file, and lets a renderer skip empty space at 32³ without decoding.
  // Set: exactly these shapes (an empty vector: none). Not with a lossy chain: the tables
  // would describe the lossless values, not the decoded ones.
  std::optional<std::vector<SubBrickShape>> sub_brick_stats;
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

// Resolve: the options completed and checked for this volume, as build_file uses them —
// the chain resolved (resolve_codec_chain), the sub-brick shapes chosen (the rule above),
// checked against the brick size and made unique, memory_budget and threads made
// explicit; the volume's geometry, components and metadata checked against the limits
// readers enforce. build_file resolves what it is given (resolving a resolved value
// changes nothing); resolving first lets a caller show or record the complete settings,
// or fail before it opens anything. Errors: kInvalidArgument (the message names the option).
BRICKFMT_API Result<BuildOptions> resolve_build_options(const VolumeDesc& volume, const BuildOptions& options);

// The memory the builder's fixed buffers need for this volume and these options
// (staging of compressed bricks comes on top, up to the rest of the budget); 0 when the
// options do not resolve for this volume (build_file then says why).
BRICKFMT_API std::uint64_t estimate_build_memory(const VolumeDesc& volume, const BuildOptions& options);
// min(2 GiB, a quarter of physical memory).
BRICKFMT_API std::uint64_t default_memory_budget();

// Lossy files (zfp, quantize) record their bound in description.lossy; their per-brick
// min/max and histograms describe the decoded values.
// Sets no process-wide state: the work runs in a task arena of `threads` (TBB caps it at
// the core count unless the host raised tbb::global_control itself), so the host's own
// TBB work and other builds in the same process are not limited by it.
// Errors: those of resolve_build_options (kInvalidArgument), kOutOfMemory (the budget
// cannot hold the working buffers; the message says how much is needed), kIo,
// kCorrupt (from the source), kCancelled.
BRICKFMT_API Result<BuildReport> build_file(SlabSource& source, const BuildOptions& options,
                                            const std::string& output_path);

}  // namespace brickfmt
