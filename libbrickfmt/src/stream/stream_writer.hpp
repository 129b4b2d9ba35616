// The streaming writer behind brickfmt/stream.h: steps of z-ordered bytes in, one .brick
// file per step out, built by build_file on the stream's own worker thread from a bounded
// hand-off queue, and a series manifest (spec/SERIES.md) rewritten atomically after each.
//
// Why a worker thread and a queue rather than a restructured builder: build_file pulls
// slices in z order (SlabSource), which is exactly the order a simulation pushes them in;
// running it on a thread of its own turns the pull into a push with no change to the
// builder, so a step's file is the file brick-convert makes — the same code on the same
// bytes — and the producer only ever copies into the queue (or waits while it is full).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "brickfmt/builder.hpp"
#include "brickfmt/series.hpp"
#include "stream/hand_off_queue.hpp"
#include "stream/step_pattern.hpp"
#include "stream/stream_settings.hpp"

namespace brickfmt::detail {

struct StreamStats {
  std::uint64_t steps_written = 0, steps_failed = 0, bytes_in = 0, bytes_out = 0;
  std::uint64_t queue_bytes = 0, queue_peak_bytes = 0;
  double producer_wait_seconds = 0, build_seconds = 0;
};

class StreamWriter {
 public:
  // Checks the volume, the settings for it, the budget and the output directories, writes
  // an empty manifest, starts the worker. Errors: kInvalidArgument, kOutOfMemory, kIo.
  static Result<std::unique_ptr<StreamWriter>> open(const std::string& pattern, const VolumeDesc& volume,
                                                    const StreamSettings& settings);
  // The checks of open, without opening anything. Errors: as open.
  static Status check(const std::string& pattern, const VolumeDesc& volume, const StreamSettings& settings) {
    return prepare(pattern, volume, settings).status();
  }
  ~StreamWriter();  // close()
  StreamWriter(const StreamWriter&) = delete;
  StreamWriter& operator=(const StreamWriter&) = delete;

  Status set_metadata(const std::string& key, const std::string& value);
  Status begin_step(std::int64_t step, double time, const std::string* path);
  Status put_bytes(const std::byte* data, std::uint64_t bytes, bool borrow);
  Status put_file(int fd, std::uint64_t offset, std::uint64_t bytes);
  Status put_slab(std::uint64_t z0, std::uint64_t nz, const std::byte* data, std::uint64_t bytes, bool borrow);
  Status put_block(const Vec3u& origin, const Vec3u& extent, const std::byte* data, std::uint64_t bytes, bool borrow);
  Status end_step();
  Status abandon_step();
  Status wait();
  Status poll();  // wait's report, without waiting: failures of the steps finished so far
  Status close();
  StreamStats stats() const;

 private:
  struct Job {
    std::int64_t step = 0;
    double time = 0;
    std::string path;
    VolumeDesc volume;
    BuildOptions options;
  };
  struct Failure {
    std::uint64_t seq;
    Status status;
    bool reported = false;
  };

  struct Prepared {
    VolumeDesc volume;  // with the raw dump's source metadata
    StepPattern pattern;
    BuildOptions options;
    std::string manifest;  // empty: none
  };
  static Result<Prepared> prepare(const std::string& pattern, const VolumeDesc& volume, const StreamSettings& settings);
  StreamWriter(const VolumeDesc& volume, const StreamSettings& settings, StepPattern pattern, BuildOptions options,
               std::string manifest_path);
  void run_worker();
  Status write_manifest();                                        // the worker's (and open's) manifest_
  Status record_step(const Job& job, const BuildReport& report);  // worker: the manifest entry
  Status take_failure(std::uint64_t seq);
  // With api_mutex_ held: the checks every put makes, and what follows the bytes.
  Status before_put(std::uint64_t bytes);
  Status after_put(std::uint64_t bytes, double waited);
  void close_step_files(std::uint64_t seq);  // the worker: the step's duplicated descriptors
  Status collect_failures(bool block);       // with state_mutex_ held
  Status begin_step_locked(std::int64_t step, double time, const std::string* path);  // api_mutex_ held
  Status begin_implicit_step();                                                       // api_mutex_ held
  void note_failure(std::uint64_t seq, const Job& job, const Status& status);

  // Fixed at open.
  const VolumeDesc volume_;
  const StreamSettings settings_;
  const StepPattern pattern_;
  const BuildOptions options_;
  const std::string manifest_path_;  // empty: no manifest
  const std::uint64_t plane_bytes_, step_bytes_;

  // Producer side, under api_mutex_.
  std::mutex api_mutex_;
  Metadata metadata_;
  bool step_open_ = false;
  bool closed_ = false;
  std::uint64_t seq_ = 0, next_seq_ = 0;
  std::int64_t step_index_ = 0;
  bool any_step_ = false;
  std::int64_t last_step_index_ = 0;
  std::uint64_t step_done_bytes_ = 0;
  std::vector<std::pair<int, int>> step_files_;  // put_file: the caller's descriptor → the stream's duplicate
  std::atomic<double> producer_wait_{0};
  std::atomic<std::uint64_t> bytes_in_{0};

  // Shared with the worker, under state_mutex_.
  mutable std::mutex state_mutex_;
  std::condition_variable finished_cv_;
  std::map<std::uint64_t, Job> jobs_;
  std::map<std::uint64_t, std::vector<int>> files_;  // duplicates to close once a step is built
  std::vector<Failure> failures_;
  std::uint64_t ended_ = 0, finished_ = 0;
  StreamStats worker_stats_;

  SeriesManifest manifest_;  // the worker's after open
  HandOffQueue queue_;
  std::thread worker_;
};

}  // namespace brickfmt::detail
