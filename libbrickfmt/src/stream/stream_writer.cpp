#include "stream/stream_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "brickfmt/version.hpp"
#include "io/output_file.hpp"

namespace brickfmt::detail {
namespace {

std::string directory_of(const std::string& path) {
  const std::string d = std::filesystem::path(path).parent_path().string();
  return d.empty() ? "." : d;
}

Status check_writable_directory(const std::string& file, const char* what) {
  const std::string dir = directory_of(file);
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    return io_error(std::string(what) + " " + file + ": the directory " + dir + " is missing or not writable");
  }
  return Status::ok();
}

// The step's bytes, pulled from the queue as the builder asks for slices.
class QueueSource final : public SlabSource {
 public:
  QueueSource(HandOffQueue& queue, std::uint64_t seq, const VolumeDesc& volume, std::int64_t step)
      : queue_(queue), seq_(seq), volume_(volume), step_(step) {}
  const VolumeDesc& describe() const override { return volume_; }
  Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override {
    std::size_t filled = 0;
    int read_errno = 0;
    switch (queue_.pull(seq_, out, &filled, &read_errno)) {
      case HandOffQueue::Pull::kFilled:
        return Status::ok();
      case HandOffQueue::Pull::kReadFailed:
        return io_error("step " + std::to_string(step_) + ", slice " + std::to_string(z0) +
                        ": the file its bytes were put from could not be read: " +
                        (read_errno ? std::strerror(read_errno) : "it is shorter than the bytes put"));
      case HandOffQueue::Pull::kStepEnded: {
        const std::uint64_t plane = out.size() / nz;
        return corrupt("step " + std::to_string(step_) + " ended at slice " + std::to_string(z0 + filled / plane) +
                       " of " + std::to_string(volume_.dims[2]) + ": its remaining voxels were never put");
      }
      case HandOffQueue::Pull::kStepAbandoned:
        return cancelled("step " + std::to_string(step_) + " was abandoned");
      case HandOffQueue::Pull::kShutdown:
        break;
    }
    return cancelled("the stream was closed");
  }

 private:
  HandOffQueue& queue_;
  const std::uint64_t seq_;
  const VolumeDesc& volume_;
  const std::int64_t step_;
};

std::uint64_t default_queue_bytes(std::uint64_t step_bytes) {
  const std::uint64_t two_steps = step_bytes > (~std::uint64_t{0} >> 1) ? ~std::uint64_t{0} : 2 * step_bytes;
  return std::max<std::uint64_t>(std::uint64_t{2} << 20, std::min<std::uint64_t>(std::uint64_t{256} << 20, two_steps));
}

}  // namespace

StreamWriter::StreamWriter(const VolumeDesc& volume, const StreamSettings& settings, StepPattern pattern,
                           BuildOptions options, std::string manifest_path)
    : volume_(volume),
      settings_(settings),
      pattern_(std::move(pattern)),
      options_(std::move(options)),
      manifest_path_(std::move(manifest_path)),
      plane_bytes_(volume.dims[0] * volume.dims[1] * volume.voxel_bytes()),
      step_bytes_(plane_bytes_ * volume.dims[2]),
      queue_(settings.queue ? settings.queue : default_queue_bytes(step_bytes_)) {}

Result<StreamWriter::Prepared> StreamWriter::prepare(const std::string& pattern_text, const VolumeDesc& volume,
                                                     const StreamSettings& settings) {
  BRICKFMT_ASSIGN_OR_RETURN(StepPattern pattern, StepPattern::parse(pattern_text));
  BRICKFMT_ASSIGN_OR_RETURN(BuildOptions options, to_build_options(settings));
  VolumeDesc desc = volume;
  desc.metadata = raw_dump_metadata();
  // What build_file will check, checked now: a simulation learns of a bad option at open,
  // not after computing its first step.
  BRICKFMT_ASSIGN_OR_RETURN(const BuildOptions resolved, resolve_build_options(desc, options));
  const std::uint64_t working_bytes = estimate_build_memory(desc, resolved);
  if (working_bytes > resolved.memory_budget) {
    return out_of_memory("the memory budget of " + std::to_string(resolved.memory_budget >> 20) +
                         " MiB cannot hold the " + std::to_string((working_bytes + (1 << 20) - 1) >> 20) +
                         " MiB of buffers the builder needs for this volume; raise memory= or use a smaller brick");
  }
  std::uint64_t bytes = 0;
  if (__builtin_mul_overflow(product(volume.dims), volume.voxel_bytes(), &bytes) || (bytes >> 63)) {
    return invalid_argument("the volume is larger than 2^63 bytes");
  }
  BRICKFMT_RETURN_IF_ERROR(check_writable_directory(pattern.format(0), "step file"));
  std::string manifest;
  if (!settings.manifest) {
    manifest = pattern.default_manifest();
  } else if (*settings.manifest != "none") {
    manifest = *settings.manifest;
  }
  if (!manifest.empty()) BRICKFMT_RETURN_IF_ERROR(check_writable_directory(manifest, "manifest"));
  return Prepared{std::move(desc), std::move(pattern), std::move(options), std::move(manifest)};
}

Result<std::unique_ptr<StreamWriter>> StreamWriter::open(const std::string& pattern_text, const VolumeDesc& volume,
                                                         const StreamSettings& settings) {
  BRICKFMT_ASSIGN_OR_RETURN(Prepared p, prepare(pattern_text, volume, settings));
  auto& [desc, pattern, options, manifest] = p;
  std::unique_ptr<StreamWriter> w(new StreamWriter(desc, settings, std::move(pattern), std::move(options), manifest));
  SeriesManifest& m = w->manifest_;
  m.writer = settings.writer.empty() ? std::string("brickfmt-stream ") + library_version() : settings.writer;
  m.pattern = pattern_text;
  m.volume = volume;
  m.volume.metadata.clear();
  m.settings = *find_metadata(w->options_.extra_metadata, "converter_settings");
  m.path = manifest;
  if (!manifest.empty()) BRICKFMT_RETURN_IF_ERROR(w->write_manifest());
  w->worker_ = std::thread([self = w.get()] { self->run_worker(); });
  return w;
}

StreamWriter::~StreamWriter() { (void)close(); }

Status StreamWriter::set_metadata(const std::string& key, const std::string& value) {
  if (key.empty() || key.size() > 64 * 1024 || value.size() > 16 * 1024 * 1024) {
    return invalid_argument("metadata key must be 1 byte to 64 KiB and its value at most 16 MiB");
  }
  std::lock_guard<std::mutex> lock(api_mutex_);
  if (closed_) return invalid_argument("the stream is closed");
  ::brickfmt::set_metadata(metadata_, key, value);
  return Status::ok();
}

Status StreamWriter::begin_step(std::int64_t step, double time, const std::string* path) {
  std::lock_guard<std::mutex> lock(api_mutex_);
  if (closed_) return invalid_argument("the stream is closed");
  return begin_step_locked(step, time, path);
}

Status StreamWriter::begin_step_locked(std::int64_t step, double time, const std::string* path) {
  if (step_open_) {
    return invalid_argument("begin_step(" + std::to_string(step) + "): step " + std::to_string(step_index_) +
                            " is still open (" + std::to_string(step_done_bytes_) + " of " +
                            std::to_string(step_bytes_) + " bytes put); end or abandon it first");
  }
  if (any_step_ && step <= last_step_index_) {
    return invalid_argument("begin_step(" + std::to_string(step) + "): step indices must increase (the last was " +
                            std::to_string(last_step_index_) + ")");
  }
  if (!std::isfinite(time)) return invalid_argument("begin_step: the time must be a finite number");
  if (!path && any_step_ && !pattern_.has_conversion()) {
    return invalid_argument("the pattern '" + pattern_.text() +
                            "' has no %d, so it names one file: a second step needs a pattern like out_%04d.brick");
  }
  Job job;
  job.step = step;
  job.time = time;
  job.path = path ? *path : pattern_.format(step);
  if (path) BRICKFMT_RETURN_IF_ERROR(check_writable_directory(job.path, "step file"));
  job.volume = volume_;
  for (const auto& [k, v] : metadata_) ::brickfmt::set_metadata(job.volume.metadata, k, v);
  job.options = options_;
  seq_ = next_seq_++;
  {
    std::lock_guard<std::mutex> state(state_mutex_);
    jobs_.emplace(seq_, std::move(job));
  }
  queue_.push_step_start(seq_);
  step_open_ = true;
  step_files_.clear();
  any_step_ = true;
  step_index_ = last_step_index_ = step;
  step_done_bytes_ = 0;
  return Status::ok();
}

Status StreamWriter::begin_implicit_step() {
  if (any_step_ && last_step_index_ == INT64_MAX) {
    return invalid_argument("step " + std::to_string(INT64_MAX) + " was the last index a step can have");
  }
  const std::int64_t next = any_step_ ? last_step_index_ + 1 : 0;
  return begin_step_locked(next, static_cast<double>(next), nullptr);
}

Status StreamWriter::take_failure(std::uint64_t seq) {
  for (Failure& f : failures_) {
    if (f.seq == seq) {
      f.reported = true;
      return f.status;
    }
  }
  return Status::ok();
}

Status StreamWriter::before_put(std::uint64_t bytes) {
  if (closed_) return invalid_argument("the stream is closed");
  if (!step_open_) BRICKFMT_RETURN_IF_ERROR(begin_implicit_step());
  {
    std::lock_guard<std::mutex> state(state_mutex_);
    BRICKFMT_RETURN_IF_ERROR(take_failure(seq_));
  }
  if (bytes > step_bytes_ - step_done_bytes_) {
    return invalid_argument("put of " + std::to_string(bytes) + " bytes: step " + std::to_string(step_index_) +
                            " has room for " + std::to_string(step_bytes_ - step_done_bytes_) + " more (" +
                            std::to_string(step_bytes_) + " in all)");
  }
  return Status::ok();
}

Status StreamWriter::after_put(std::uint64_t bytes, double waited) {
  producer_wait_.fetch_add(waited);
  step_done_bytes_ += bytes;
  bytes_in_.fetch_add(bytes);
  if (step_done_bytes_ == step_bytes_) {  // the last byte ends the step
    queue_.push_step_end(seq_, false);
    step_open_ = false;
    std::lock_guard<std::mutex> state(state_mutex_);
    ++ended_;
    return take_failure(seq_);
  }
  std::lock_guard<std::mutex> state(state_mutex_);
  return take_failure(seq_);
}

Status StreamWriter::put_bytes(const std::byte* data, std::uint64_t bytes, bool borrow) {
  std::lock_guard<std::mutex> lock(api_mutex_);
  if (bytes == 0) return closed_ ? invalid_argument("the stream is closed") : Status::ok();
  if (!data) return invalid_argument("put: no data (a null pointer)");
  BRICKFMT_RETURN_IF_ERROR(before_put(bytes));
  double waited = 0;
  if (borrow) {
    queue_.push_borrow(seq_, data, bytes, &waited);
  } else {
    queue_.push_copy(seq_, data, bytes, &waited);
  }
  return after_put(bytes, waited);
}

Status StreamWriter::put_file(int fd, std::uint64_t offset, std::uint64_t bytes) {
  std::lock_guard<std::mutex> lock(api_mutex_);
  if (bytes == 0) return closed_ ? invalid_argument("the stream is closed") : Status::ok();
  if (fd < 0) return invalid_argument("put_file: descriptor " + std::to_string(fd) + " is not open");
  BRICKFMT_RETURN_IF_ERROR(before_put(bytes));
  if (offset > static_cast<std::uint64_t>(INT64_MAX) - bytes) {
    return invalid_argument("put_file: offset " + std::to_string(offset) + " + " + std::to_string(bytes) +
                            " bytes is past the largest file offset");
  }
  // The stream reads through a duplicate of its own, so the caller may close its descriptor
  // after the step's last put: the duplicate lives until the step is built.
  int dup = -1;
  for (const auto& [from, to] : step_files_)
    if (from == fd) dup = to;
  if (dup < 0) {
    dup = ::fcntl(fd, F_DUPFD_CLOEXEC, 0);
    if (dup < 0) return io_error("put_file: descriptor " + std::to_string(fd) + ": " + std::strerror(errno));
    step_files_.emplace_back(fd, dup);
    std::lock_guard<std::mutex> state(state_mutex_);
    files_[seq_].push_back(dup);
  }
  double waited = 0;
  queue_.push_file(seq_, dup, offset, bytes, &waited);
  return after_put(bytes, waited);
}

void StreamWriter::close_step_files(std::uint64_t seq) {
  std::vector<int> fds;
  {
    std::lock_guard<std::mutex> state(state_mutex_);
    auto it = files_.find(seq);
    if (it == files_.end()) return;
    fds = std::move(it->second);
    files_.erase(it);
  }
  for (int fd : fds) ::close(fd);
}

Status StreamWriter::put_slab(std::uint64_t z0, std::uint64_t nz, const std::byte* data, std::uint64_t bytes,
                              bool borrow) {
  {
    std::lock_guard<std::mutex> lock(api_mutex_);
    const std::uint64_t next = step_open_ ? step_done_bytes_ / plane_bytes_ : 0;
    if (step_open_ && step_done_bytes_ % plane_bytes_ != 0) {
      return invalid_argument("put_slab: the bytes put so far end inside slice " + std::to_string(next) +
                              "; finish it with put_bytes");
    }
    if (z0 != next) {
      return invalid_argument("put_slab(z0=" + std::to_string(z0) + "): slabs come in z order; the next is slice " +
                              std::to_string(next));
    }
    if (nz == 0 || nz > volume_.dims[2] - z0 || bytes != nz * plane_bytes_) {
      return invalid_argument("put_slab(z0=" + std::to_string(z0) + ", nz=" + std::to_string(nz) + ", " +
                              std::to_string(bytes) + " bytes): want 1.." + std::to_string(volume_.dims[2] - z0) +
                              " slices of " + std::to_string(plane_bytes_) + " bytes each");
    }
  }
  return put_bytes(data, bytes, borrow);
}

Status StreamWriter::put_block(const Vec3u& origin, const Vec3u& extent, const std::byte* data, std::uint64_t bytes,
                               bool borrow) {
  for (int a = 0; a < 3; ++a) {
    if (extent[a] == 0 || origin[a] >= volume_.dims[a] || extent[a] > volume_.dims[a] - origin[a]) {
      return invalid_argument("put_block: origin " + std::to_string(origin[a]) + " + extent " +
                              std::to_string(extent[a]) + " on axis " + "xyz"[a] + " is outside the volume's " +
                              std::to_string(volume_.dims[a]) + " voxels");
    }
  }
  if (origin[0] != 0 || origin[1] != 0 || extent[0] != volume_.dims[0] || extent[1] != volume_.dims[1]) {
    return unsupported(
        "put_block: a block that does not span the whole x-y plane (a rank's box) needs the distributed "
        "conversion, which this version does not have; put whole-plane slabs (put_slab) instead");
  }
  return put_slab(origin[2], extent[2], data, bytes, borrow);
}

Status StreamWriter::end_step() {
  std::lock_guard<std::mutex> lock(api_mutex_);
  if (closed_) return invalid_argument("the stream is closed");
  std::lock_guard<std::mutex> state(state_mutex_);
  if (!step_open_) return any_step_ ? take_failure(seq_) : Status::ok();
  // Ended short: the builder will find the end before its last slice; say so now.
  queue_.push_step_end(seq_, false);
  step_open_ = false;
  ++ended_;
  Status early = take_failure(seq_);
  if (!early) return early;
  Status s =
      corrupt("step " + std::to_string(step_index_) + " ended after " + std::to_string(step_done_bytes_) + " of its " +
              std::to_string(step_bytes_) + " bytes (slice " + std::to_string(step_done_bytes_ / plane_bytes_) +
              " of " + std::to_string(volume_.dims[2]) + "): no file");
  failures_.push_back({seq_, s, true});  // the worker's own failure of this step is then not reported again
  return s;
}

Status StreamWriter::abandon_step() {
  std::lock_guard<std::mutex> lock(api_mutex_);
  if (closed_ || !step_open_) return Status::ok();
  queue_.push_step_end(seq_, true);
  step_open_ = false;
  std::lock_guard<std::mutex> state(state_mutex_);
  ++ended_;
  return Status::ok();
}

Status StreamWriter::wait() { return collect_failures(true); }

Status StreamWriter::poll() { return collect_failures(false); }

Status StreamWriter::collect_failures(bool block) {
  std::unique_lock<std::mutex> state(state_mutex_);
  if (block) finished_cv_.wait(state, [&] { return finished_ >= ended_; });
  Status first;
  std::size_t more = 0;
  for (Failure& f : failures_) {
    if (f.reported) continue;
    f.reported = true;
    if (first.is_ok()) {
      first = f.status;
    } else {
      ++more;
    }
  }
  if (more) return first.with_context("(and " + std::to_string(more) + " more failed step(s)) ");
  return first;
}

Status StreamWriter::close() {
  Status abandoned;
  {
    std::lock_guard<std::mutex> lock(api_mutex_);
    if (closed_) return Status::ok();
    if (step_open_) {
      abandoned = cancelled("the stream was closed with step " + std::to_string(step_index_) + " open (" +
                            std::to_string(step_done_bytes_) + " of " + std::to_string(step_bytes_) +
                            " bytes put): it was abandoned, no file");
      queue_.push_step_end(seq_, true);
      step_open_ = false;
      std::lock_guard<std::mutex> state(state_mutex_);
      ++ended_;
    }
    closed_ = true;
  }
  Status s = wait();
  queue_.shut_down();
  if (worker_.joinable()) worker_.join();
  return !s.is_ok() ? s : abandoned;
}

StreamStats StreamWriter::stats() const {
  StreamStats s;
  {
    std::lock_guard<std::mutex> state(state_mutex_);
    s = worker_stats_;
  }
  s.bytes_in = bytes_in_.load();
  s.producer_wait_seconds = producer_wait_.load();
  s.queue_bytes = queue_.bytes_waiting();
  s.queue_peak_bytes = queue_.peak_bytes_waiting();
  return s;
}

Status StreamWriter::write_manifest() {
  BRICKFMT_ASSIGN_OR_RETURN(OutputFile out, OutputFile::create(manifest_path_));
  const std::string text = encode_series_manifest(manifest_);
  BRICKFMT_RETURN_IF_ERROR(out.write(std::as_bytes(std::span(text.data(), text.size()))));
  return out.commit(settings_.fsync);
}

Status StreamWriter::record_step(const Job& job, const BuildReport& report) {
  if (manifest_path_.empty()) return Status::ok();
  SeriesStep s;
  s.step = job.step;
  s.time = job.time;
  const std::filesystem::path file = std::filesystem::absolute(job.path).lexically_normal();
  const std::filesystem::path dir = std::filesystem::absolute(manifest_path_).lexically_normal().parent_path();
  s.file = file.lexically_relative(dir).generic_string();
  if (s.file.empty()) s.file = file.generic_string();
  BRICKFMT_ASSIGN_OR_RETURN(s.file_xxh3, checksum_whole_file(job.path, &s.file_bytes));
  if (s.file_bytes != report.file_bytes) {
    return io_error(job.path + ": changed while the manifest was written (" + std::to_string(s.file_bytes) +
                    " bytes, the builder wrote " + std::to_string(report.file_bytes) + ")");
  }
  manifest_.steps.push_back(s);
  return write_manifest().with_context("step " + std::to_string(job.step) + " was written to " + job.path +
                                       ", but the series manifest was not updated: ");
}

void StreamWriter::note_failure(std::uint64_t seq, const Job& job, const Status& status) {
  std::lock_guard<std::mutex> state(state_mutex_);
  for (const Failure& f : failures_)
    if (f.seq == seq) return;  // end_step already said why
  failures_.push_back({seq, status.with_context("step " + std::to_string(job.step) + " (" + job.path + "): ")});
}

void StreamWriter::run_worker() {
  while (auto seq = queue_.next_step()) {
    Job job;
    {
      std::lock_guard<std::mutex> state(state_mutex_);
      auto it = jobs_.find(*seq);
      if (it == jobs_.end()) continue;  // cannot happen: begin_step files the job first
      job = std::move(it->second);
      jobs_.erase(it);
    }
    const auto t0 = std::chrono::steady_clock::now();
    QueueSource source(queue_, *seq, job.volume, job.step);
    Result<BuildReport> report = build_file(source, job.options, job.path);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!report) note_failure(*seq, job, report.status());  // before draining: puts stop early
    const HandOffQueue::Pull ending = queue_.finish_step(*seq);
    close_step_files(*seq);
    Status status = report ? record_step(job, *report) : Status::ok();
    if (!status.is_ok()) note_failure(*seq, job, status);
    std::lock_guard<std::mutex> state(state_mutex_);
    worker_stats_.build_seconds += seconds;
    if (report && status.is_ok()) {
      ++worker_stats_.steps_written;
      worker_stats_.bytes_out += report->file_bytes;
    } else {
      ++worker_stats_.steps_failed;
      // A step the caller abandoned failed at its request: not an error to report.
      if (ending == HandOffQueue::Pull::kStepAbandoned) {
        for (Failure& f : failures_)
          if (f.seq == *seq) f.reported = true;
      }
    }
    ++finished_;
    finished_cv_.notify_all();
  }
}

}  // namespace brickfmt::detail
