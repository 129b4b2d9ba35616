// brick-export's writers: the same views brick-serve serves, written once as
// static trees for object stores and plain web servers — Neuroglancer
// precomputed (unsharded files, or neuroglancer_uint64_sharded_v1 shards)
// and OME-Zarr 0.4. One chunk is one brick, so memory is a batch of
// decoded bricks (one per thread) whatever the volume's size.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "atomic_directory.hpp"
#include "brickfmt/brick_cache.hpp"
#include "views/sharding.hpp"

namespace brickexport {

struct ExportOptions {
  enum class Format { kPrecomputed, kOmeZarr } format = Format::kPrecomputed;
  bool sharded = false;
  int shard_bits = -1, minishard_bits = -1, preshift_bits = -1;  // -1: chosen per level
  brickserve::ShardHash hash = brickserve::ShardHash::kIdentity;
  int gzip_level = 1;    // 0: raw (sharded data and minishard indices, Zarr chunks)
  unsigned threads = 1;  // bricks decoded at once
  std::function<bool(double fraction, std::uint64_t bytes)> progress;  // false: stop (kCancelled)
};

struct ExportSummary {
  std::uint64_t files = 0, bytes = 0, chunks = 0;
  std::vector<std::string> warnings;
  nlohmann::json sharding = nlohmann::json::array();  // per level, for sharded precomputed
};

// Bytes one in-flight brick needs (decoded with ghosts + its chunk + its encoding).
std::uint64_t bytes_per_brick_in_flight(const brickfmt::Reader& reader);

// Writes the tree into `out` (not yet committed). Errors: the reader's, kIo, kCancelled.
brickfmt::Status export_tree(brickfmt::BrickCache& cache, const std::string& name, const ExportOptions& options,
                             brickcli::AtomicDirectory& out, ExportSummary* summary);

}  // namespace brickexport
