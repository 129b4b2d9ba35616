// One build of the sweep, in a forked child: open the input (any importer, or
// a .brick file through BrickFileSource), brickfmt::build_file, report. The
// parent waits with wait4, so ru_maxrss is that build's own peak RSS.
#pragma once

#include <cstdint>
#include <string>

#include "brickfmt/builder.hpp"
#include "brickfmt/status.hpp"
#include "volume_input.hpp"

namespace brickbench {

struct InputSpec {
  std::string path;
  brickconv::ImportOptions import;
  bool is_brick = false;  // an existing .brick file: rebuilt from its level 0
};

struct BuildResult {
  double seconds = 0;  // build_file's own wall time (opening the input excluded)
  std::uint64_t input_bytes = 0, file_bytes = 0, payload_bytes = 0, bricks = 0, constant_bricks = 0;
  std::uint64_t peak_rss_bytes = 0;  // the child's ru_maxrss
};

bool is_brick_file(const std::string& path);

// The input's description (opened in this process, nothing read beyond headers).
brickfmt::Result<brickfmt::VolumeDesc> describe_input(const InputSpec& input);

// Builds `output` from `input` in a child process. `note` labels the progress
// line the child draws when `progress`. Errors: the build's, kInternal (fork,
// a child that died), kCancelled (interrupted).
brickfmt::Result<BuildResult> build_in_child(const InputSpec& input, const brickfmt::BuildOptions& options,
                                             const std::string& output, const std::string& note, bool progress);

}  // namespace brickbench
