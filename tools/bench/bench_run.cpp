#include "bench_run.hpp"

#include <sys/utsname.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <optional>

#include "bench_metrics.hpp"
#include "bench_read.hpp"
#include "bench_render.hpp"
#include "brickfmt/brick_source.hpp"
#include "brickfmt/reader.hpp"
#include "cli_common.hpp"
#include "image_io.hpp"

namespace brickbench {
namespace {

using brickfmt::Status;

std::string machine_text() {
  std::string model;
  std::ifstream cpu("/proc/cpuinfo");
  for (std::string line; std::getline(cpu, line);)
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  std::string load;
  std::ifstream la("/proc/loadavg");
  la >> load;
  return std::to_string(::sysconf(_SC_NPROCESSORS_ONLN)) + " cores (" + model + "), load " + load;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
  return buf;
}

RunInfo run_info(const BenchRequest& q, const std::string& command, const brickfmt::VolumeDesc& desc) {
  RunInfo info;
  info.input = q.input.path;
  info.command = command;
  info.machine = machine_text();
  info.started = utc_now();
  info.volume = std::to_string(desc.dims[0]) + "x" + std::to_string(desc.dims[1]) + "x" + std::to_string(desc.dims[2]) +
                " " + brickfmt::voxel_type_name(desc.type);
  info.width = q.render.width;
  info.height = q.render.height;
  info.rotation_views = q.views;
  info.zoom_views = q.zoom_views;
  info.steady_frames = q.render.steady_frames;
  info.tf = q.render.tf;
  info.size_budget_text = q.out.size_budget;
  info.time_budget_text = q.out.time_budget;
  return info;
}

// Storage numbers of a built file.
Status fill_storage(const std::string& path, Row* row) {
  BRICKFMT_ASSIGN_OR_RETURN(brickfmt::Reader reader, brickfmt::Reader::open(path));
  const brickfmt::FileDescription& d = reader.description();
  row->file_bytes = reader.file_bytes();
  row->brick = static_cast<std::uint32_t>(d.brick_inner[0]);
  row->ghost = d.ghost;
  row->codec = brickfmt::to_string(d.codec);
  row->layout = brickfmt::layout_name(d.layout);
  row->input_bytes = brickfmt::product(d.volume.dims) * d.volume.voxel_bytes();
  row->ghost_formula = ghost_overhead_formula(d.brick_inner, d.ghost);
  row->ghost_measured = ghost_overhead_measured(d.levels, d.brick_inner, d.ghost);
  row->level_bytes.clear();
  for (std::size_t k = 0; k < reader.level_count(); ++k) {
    std::uint64_t b = 0;
    for (const brickfmt::BrickRecord& r : reader.bricks(k)) b += r.stored_bytes;
    row->level_bytes.push_back(b);
  }
  return Status::ok();
}

// --work (created if need be) or a new directory in $TMPDIR; what was put there
// goes when the run ends, unless --keep.
class WorkDir {
 public:
  static brickfmt::Result<std::unique_ptr<WorkDir>> create(const std::string& work, bool keep) {
    auto w = std::unique_ptr<WorkDir>(new WorkDir(keep));
    std::error_code ec;
    if (!work.empty()) {
      w->dir_ = work;
      std::filesystem::create_directories(w->dir_, ec);
    } else {
      const char* t = std::getenv("TMPDIR");
      std::string tmpl = std::string(t && *t ? t : "/tmp") + "/brick-bench-XXXXXX";
      if (!::mkdtemp(tmpl.data())) return brickfmt::io_error(tmpl + ": cannot create the work directory");
      w->dir_ = tmpl;
      w->made_ = true;
    }
    if (ec) return brickfmt::io_error(w->dir_.string() + ": " + ec.message());
    return w;
  }
  ~WorkDir() {
    if (keep_) return;
    std::error_code ec;
    for (const auto& f : files_) std::filesystem::remove(f, ec);
    if (made_) std::filesystem::remove(dir_, ec);
  }
  // A new file's path, removed with the directory.
  std::string add(const std::string& name) {
    files_.push_back((dir_ / name).string());
    return files_.back();
  }

 private:
  explicit WorkDir(bool keep) : keep_(keep) {}
  std::filesystem::path dir_;
  bool made_ = false, keep_;
  std::vector<std::string> files_;
};

// The run: rows[i] of a built setting has its file at paths[i] (built rows come first).
class BenchRun {
 public:
  BenchRun(const BenchRequest& q, RunInfo info, WorkDir& dir)
      : q_(q), dir_(dir), rotation_(rotation_views(q.views, q.render)), zoom_(zoom_in_views(q.zoom_views, q.render)) {
    results_.info = std::move(info);
  }

  Status build(const std::vector<Setting>& settings);
  // The lossy settings of float data, built; the reason in info.lossy_note when there are none.
  Status build_lossy(const Setting& base, brickfmt::VoxelType type);
  Status measure_stored();
  Status measure_served(const Setting& base);
  Status measure_lossy();
  Status measure_trades();
  // The progress line of the measurements (each build draws its own, in its child).
  void start_progress() { line_.emplace(!q_.common.quiet); }
  BenchResults finish() {
    line_.reset();
    return std::move(results_);
  }

 private:
  brickfmt::Result<SequenceRow> render_and_read(std::size_t i, const std::vector<brickview::CameraSpec>& path,
                                                const char* what, double fraction);
  Status add_trade_rows(RowKind kind, const std::vector<double>& values, double reference);

  const BenchRequest& q_;
  WorkDir& dir_;
  std::optional<brickcli::ProgressLine> line_;
  const std::vector<brickview::CameraSpec> rotation_, zoom_;
  BenchResults results_;
  std::vector<Row>& rows_ = results_.rows;
  std::vector<std::string> paths_;
  bool have_lossy_ = false;
  brickview::Image base_image_;  // the base's first rotation view
};

Status BenchRun::build(const std::vector<Setting>& settings) {
  for (std::size_t i = 0; i < settings.size(); ++i) {
    const Setting& s = settings[i];
    const std::string path = dir_.add("setting-" + std::to_string(paths_.size()) + ".brick");
    const std::string note = "build " + std::to_string(i + 1) + "/" + std::to_string(settings.size()) + " " + s.name;
    BRICKFMT_ASSIGN_OR_RETURN(BuildResult b, build_in_child(q_.input, s.options, path, note, !q_.common.quiet));
    Row r;
    r.kind = s.lossy ? RowKind::kLossy : RowKind::kGrid;
    r.name = s.name;
    r.build = b;
    BRICKFMT_RETURN_IF_ERROR(fill_storage(path, &r));
    rows_.push_back(r);
    paths_.push_back(path);
  }
  return Status::ok();
}

Status BenchRun::build_lossy(const Setting& base, brickfmt::VoxelType type) {
  if (!brickfmt::voxel_type_is_float(type)) {
    results_.info.lossy_note = std::string("Lossy settings skipped: the data are ") + brickfmt::voxel_type_name(type) +
                               " (integers); zfp and quantisation apply to float32/float64 volumes only.";
    return Status::ok();
  }
  if (q_.lossy == "none" || q_.lossy.empty()) {
    results_.info.lossy_note = "Lossy settings skipped (--lossy none).";
    return Status::ok();
  }
  BRICKFMT_ASSIGN_OR_RETURN(auto vol, brickview::open_volume(brickview::VolumeOpenOptions{paths_.front()}));
  BRICKFMT_ASSIGN_OR_RETURN(const std::vector<Setting> lossy, lossy_settings(q_.lossy, base, vol->hi - vol->lo));
  have_lossy_ = !lossy.empty();
  return build(lossy);
}

// Renders built file i along `path`, then reads the bricks it paged.
brickfmt::Result<SequenceRow> BenchRun::render_and_read(std::size_t i, const std::vector<brickview::CameraSpec>& path,
                                                        const char* what, double fraction) {
  const Row& r = rows_[i];
  line_->update(fraction, 0, "render " + r.name + ": " + what);
  BRICKFMT_ASSIGN_OR_RETURN(SequenceResult sr,
                            render_sequence(brickview::VolumeOpenOptions{paths_[i]}, path, q_.render));
  line_->update(fraction, 0, "read " + r.name + ": " + what);
  BRICKFMT_ASSIGN_OR_RETURN(brickfmt::Reader reader, brickfmt::Reader::open(paths_[i]));
  BRICKFMT_ASSIGN_OR_RETURN(ReadResult rr, time_reads(reader, paths_[i], sr.bricks));
  results_.info.cold_possible = results_.info.cold_possible || rr.cold;
  return SequenceRow{std::move(sr), rr};
}

// Each lossless file: the rotation and the zoom-in rendered, their bricks read.
Status BenchRun::measure_stored() {
  std::size_t grid_rows = 0;
  for (const Row& r : rows_) grid_rows += r.kind == RowKind::kGrid;
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    if (rows_[i].kind != RowKind::kGrid) continue;
    const double fraction = double(i) / double(grid_rows);
    BRICKFMT_ASSIGN_OR_RETURN(SequenceRow a, render_and_read(i, rotation_, "rotation", fraction));
    BRICKFMT_ASSIGN_OR_RETURN(SequenceRow z, render_and_read(i, zoom_, "zoom-in", fraction));
    if (i == 0) base_image_ = a.render.first_image;
    a.render.bricks.clear();
    z.render.bricks.clear();
    rows_[i].rotation = std::move(a);
    rows_[i].zoom = std::move(z);
  }
  return Status::ok();
}

// Small bricks served by the rebricker from the largest stored ones (the base's ghost, codec and layout).
Status BenchRun::measure_served(const Setting& base) {
  const std::uint32_t largest = q_.lists.bricks.back();
  std::optional<std::size_t> source;
  for (std::size_t i = 0; i < rows_.size(); ++i)
    if (rows_[i].kind == RowKind::kGrid && rows_[i].brick == largest && rows_[i].ghost == base.options.ghost &&
        rows_[i].codec == brickfmt::to_string(base.options.chain.codec) &&
        rows_[i].layout == brickfmt::layout_name(base.options.layout))
      source = i;
  if (!source) return Status::ok();
  Row proto;  // what every served row shares with its source
  proto.kind = RowKind::kServed;
  proto.brick = largest;
  proto.ghost = rows_[*source].ghost;
  proto.codec = rows_[*source].codec;
  proto.layout = rows_[*source].layout;
  proto.file_bytes = rows_[*source].file_bytes;
  proto.input_bytes = rows_[*source].input_bytes;
  for (std::uint32_t b : q_.lists.bricks) {
    if (b >= largest) continue;
    Row r = proto;
    r.name = "b" + std::to_string(largest) + " served as " + std::to_string(b) + " g" + std::to_string(r.ghost);
    r.served = b;
    brickview::VolumeOpenOptions vo{paths_[*source]};
    vo.serve_inner = {b, b, b};
    line_->update(0.9, 0, r.name);
    BRICKFMT_ASSIGN_OR_RETURN(SequenceResult a, render_sequence(vo, rotation_, q_.render));
    BRICKFMT_ASSIGN_OR_RETURN(SequenceResult z, render_sequence(vo, zoom_, q_.render));
    a.bricks.clear();
    z.bricks.clear();
    r.rotation = SequenceRow{std::move(a), std::nullopt};
    r.zoom = SequenceRow{std::move(z), std::nullopt};
    rows_.push_back(std::move(r));
  }
  return Status::ok();
}

// The base's level-0 decode rate; each lossy file's, its data error of level 0 and image error.
Status BenchRun::measure_lossy() {
  BRICKFMT_ASSIGN_OR_RETURN(brickfmt::Reader base_reader, brickfmt::Reader::open(paths_.front()));
  BRICKFMT_ASSIGN_OR_RETURN(const double rate, decode_level0_rate(base_reader));
  rows_.front().decode_mb_s = rate / 1e6;
  if (!have_lossy_) return Status::ok();
  line_->update(0.95, 0, "lossy: reading the lossless level 0");
  constexpr std::uint64_t kNoLimit = std::uint64_t{1} << 40;
  BRICKFMT_ASSIGN_OR_RETURN(const std::vector<float> ref, brickfmt::read_level_as_float(base_reader, 0, 0, kNoLimit));
  double lo = INFINITY, hi = -INFINITY;
  for (float v : ref)
    if (std::isfinite(v)) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    Row& r = rows_[i];
    if (r.kind != RowKind::kLossy) continue;
    line_->update(0.95, 0, "lossy " + r.name);
    BRICKFMT_ASSIGN_OR_RETURN(brickfmt::Reader reader, brickfmt::Reader::open(paths_[i]));
    BRICKFMT_ASSIGN_OR_RETURN(const double dr, decode_level0_rate(reader));
    r.decode_mb_s = dr / 1e6;
    BRICKFMT_ASSIGN_OR_RETURN(const std::vector<float> data, brickfmt::read_level_as_float(reader, 0, 0, kNoLimit));
    const DataError e = compare_data(ref, data, hi - lo);
    r.data_max_abs = e.max_abs;
    r.data_psnr_db = e.psnr_db;
    BRICKFMT_ASSIGN_OR_RETURN(SequenceResult img,
                              render_sequence(brickview::VolumeOpenOptions{paths_[i]}, {rotation_.front()}, q_.render));
    BRICKFMT_ASSIGN_OR_RETURN(brickview::ImageDifference d, brickview::compare_images(base_image_, img.first_image));
    r.image_psnr_db = d.psnr_db;
  }
  return Status::ok();
}

// One row per value of a trade (lod-bias or rate) on the base's first rotation
// view, its image against the render at `reference`.
Status BenchRun::add_trade_rows(RowKind kind, const std::vector<double>& values, double reference) {
  std::vector<Row> out;
  std::optional<brickview::Image> ref_image;
  for (double v : values) {
    RenderConfig c = q_.render;
    (kind == RowKind::kLodBias ? c.settings.lod_bias : c.settings.rate) = v;
    const std::string name = std::string(row_kind_name(kind)) + " " + std::to_string(v);
    line_->update(0.98, 0, name);
    BRICKFMT_ASSIGN_OR_RETURN(SequenceResult sr,
                              render_sequence(brickview::VolumeOpenOptions{paths_.front()}, {rotation_.front()}, c));
    if (v == reference) ref_image = sr.first_image;
    Row r;
    r.kind = kind;
    r.name = name;
    r.parameter = v;
    r.brick = rows_.front().brick;
    r.ghost = rows_.front().ghost;
    r.rotation = SequenceRow{std::move(sr), std::nullopt};
    out.push_back(std::move(r));
  }
  for (Row& r : out) {
    if (ref_image) {
      BRICKFMT_ASSIGN_OR_RETURN(brickview::ImageDifference d,
                                brickview::compare_images(*ref_image, r.rotation->render.first_image));
      r.image_psnr_db = d.psnr_db;
    }
    r.rotation->render.bricks.clear();
    rows_.push_back(std::move(r));
  }
  return Status::ok();
}

// Level-of-detail bias against lod-bias 0 (else the first), sampling rate against the highest rate.
Status BenchRun::measure_trades() {
  const std::vector<double>& biases = q_.lod_biases;
  const double bias_ref = std::find(biases.begin(), biases.end(), 0.0) != biases.end() ? 0.0 : biases.front();
  BRICKFMT_RETURN_IF_ERROR(add_trade_rows(RowKind::kLodBias, biases, bias_ref));
  return add_trade_rows(RowKind::kRate, q_.rates, *std::max_element(q_.rates.begin(), q_.rates.end()));
}

}  // namespace

brickfmt::Result<BenchResults> run_bench(const BenchRequest& q, const std::string& command) {
  BRICKFMT_ASSIGN_OR_RETURN(const brickfmt::VolumeDesc desc, describe_input(q.input));
  brickcli::install_interrupt_handler();
  BRICKFMT_ASSIGN_OR_RETURN(std::unique_ptr<WorkDir> dir, WorkDir::create(q.out.work, q.out.keep));
  const std::vector<Setting> settings = sweep_settings(q.lists, q.build);
  const Setting& base = settings.front();
  RunInfo info = run_info(q, command, desc);
  info.base = base.name;
  BenchRun run(q, std::move(info), *dir);
  // Builds first, each in a child: fork before this process starts any worker thread.
  BRICKFMT_RETURN_IF_ERROR(run.build(settings));
  BRICKFMT_RETURN_IF_ERROR(run.build_lossy(base, desc.type));
  std::optional<tbb::global_control> threads_control;
  if (q.common.threads > 0) threads_control.emplace(tbb::global_control::max_allowed_parallelism, q.common.threads);
  run.start_progress();
  BRICKFMT_RETURN_IF_ERROR(run.measure_stored());
  BRICKFMT_RETURN_IF_ERROR(run.measure_served(base));
  BRICKFMT_RETURN_IF_ERROR(run.measure_lossy());
  BRICKFMT_RETURN_IF_ERROR(run.measure_trades());
  return run.finish();
}

}  // namespace brickbench
