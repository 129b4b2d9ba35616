#include "bench_charts.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "bench_plot.hpp"
#include "bench_text.hpp"

namespace brickbench {
namespace {

constexpr const char* kBrickAxis = "inner brick size (voxels per axis, log2)";

// Against a setting (brick size, file size) lines join points in x order; a
// trade curve (time against error) keeps the order of its parameter.
void sort_by_x(Series& s) {
  std::vector<std::size_t> order(s.points.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return s.points[a] < s.points[b]; });
  std::vector<std::pair<double, double>> in_order;
  std::vector<std::string> labels;
  for (std::size_t i : order) {
    in_order.push_back(s.points[i]);
    if (i < s.labels.size()) labels.push_back(s.labels[i]);
  }
  s.points = std::move(in_order);
  if (!s.labels.empty()) s.labels = std::move(labels);
}

// Writes `chart` as dir/name unless nothing was measured for it.
brickfmt::Status emit_chart(const std::string& dir, const std::string& name, LineChart chart,
                            std::vector<std::string>* written) {
  std::size_t points = 0;
  for (Series& s : chart.series) {
    points += s.points.size();
    if (name.find("-time-vs-") == std::string::npos) sort_by_x(s);
  }
  if (points == 0) return brickfmt::Status::ok();
  const std::string path = (std::filesystem::path(dir) / name).string();
  BRICKFMT_RETURN_IF_ERROR(write_line_chart(path, chart));
  written->push_back(path);
  return brickfmt::Status::ok();
}

struct BrickSizeCharts {
  LineChart size, render, build, read;
};

// Grid rows that differ only in brick size, one series per (ghost, codec, layout);
// the rebricker's served sizes join the render chart.
BrickSizeCharts brick_size_charts(const RunInfo& info, const std::vector<Row>& rows) {
  BrickSizeCharts c{
      {"Stored size against brick size: " + info.input, kBrickAxis, "stored size (MiB)", true, true, {}},
      {"Render time against brick size (" + std::to_string(info.width) + "x" + std::to_string(info.height) + ")",
       kBrickAxis,
       "steady render time (ms per frame)",
       true,
       true,
       {}},
      {"Build time against brick size", kBrickAxis, "conversion time (s)", true, true, {}},
      {"Read time of the rotation's bricks", kBrickAxis, "time (ms)", true, true, {}}};
  std::map<std::string, std::vector<const Row*>> by_rest;
  for (const Row& r : rows)
    if (r.kind == RowKind::kGrid) by_rest["g" + std::to_string(r.ghost) + " " + r.codec + " " + r.layout].push_back(&r);
  for (const auto& [rest, list] : by_rest) {
    if (list.size() < 2) continue;
    Series s{rest, {}, {}}, t{rest + " rotation", {}, {}}, z{rest + " zoom-in", {}, {}}, b{rest, {}, {}};
    Series io{rest + " I/O warm", {}, {}}, cold{rest + " I/O cold", {}, {}}, dec{rest + " decode", {}, {}};
    for (const Row* r : list) {
      const double x = double(r->brick);
      s.points.push_back({x, double(r->file_bytes) / kMiB});
      if (r->build) b.points.push_back({x, r->build->seconds});
      if (r->rotation) t.points.push_back({x, r->rotation->render.steady_ms});
      if (r->zoom) z.points.push_back({x, r->zoom->render.steady_ms});
      if (r->rotation && r->rotation->read) {
        io.points.push_back({x, r->rotation->read->io_warm_ms});
        dec.points.push_back({x, r->rotation->read->decode_ms()});
        if (r->rotation->read->cold) cold.points.push_back({x, r->rotation->read->io_cold_ms});
      }
    }
    c.size.series.push_back(s);
    c.render.series.insert(c.render.series.end(), {t, z});
    c.build.series.push_back(b);
    c.read.series.push_back(io);
    if (!cold.points.empty()) c.read.series.push_back(cold);
    c.read.series.push_back(dec);
  }
  Series served{"served by the rebricker", {}, {}};
  for (const Row& r : rows)
    if (r.kind == RowKind::kServed && r.rotation)
      served.points.push_back({double(r.served), r.rotation->render.steady_ms});
  if (!served.points.empty()) c.render.series.push_back(served);
  return c;
}

// Ghost overhead: measured against the formula, per ghost width over brick size.
LineChart ghost_chart(const std::vector<Row>& rows) {
  LineChart ghost{"Ghost overhead (Fig. 3.6): measured and ((b+2g)/b)^3",
                  kBrickAxis,
                  "stored voxels per inner voxel (ratio)",
                  true,
                  false,
                  {}};
  std::map<std::uint32_t, std::pair<Series, Series>> by_ghost;
  for (const Row& r : rows)
    if (r.kind == RowKind::kGrid) {
      auto& [m, f] = by_ghost[r.ghost];
      m.name = "g" + std::to_string(r.ghost) + " measured";
      f.name = "g" + std::to_string(r.ghost) + " formula";
      m.points.push_back({double(r.brick), r.ghost_measured});
      f.points.push_back({double(r.brick), r.ghost_formula});
    }
  for (auto& [g, mf] : by_ghost) {
    for (Series* s : {&mf.first, &mf.second}) {
      std::sort(s->points.begin(), s->points.end());
      s->points.erase(std::unique(s->points.begin(), s->points.end()), s->points.end());
    }
    ghost.series.push_back(mf.first);
    ghost.series.push_back(mf.second);
  }
  return ghost;
}

// Lossy: size against data PSNR and image PSNR.
LineChart lossy_chart(const std::vector<Row>& rows) {
  LineChart lossy{
      "Lossy coding: size against error", "stored size (MiB)", "PSNR against lossless (dB)", false, false, {}};
  Series ld{"data PSNR", {}, {}}, li{"image PSNR", {}, {}};
  for (const Row& r : rows)
    if (r.kind == RowKind::kLossy) {
      if (r.data_psnr_db && std::isfinite(*r.data_psnr_db)) {
        ld.points.push_back({double(r.file_bytes) / kMiB, *r.data_psnr_db});
        ld.labels.push_back(r.name);
      }
      if (r.image_psnr_db && std::isfinite(*r.image_psnr_db))
        li.points.push_back({double(r.file_bytes) / kMiB, *r.image_psnr_db});
    }
  if (!ld.points.empty()) lossy.series = {ld, li};
  return lossy;
}

// Level-of-detail bias or sampling rate: render time against image error, labelled with the parameter.
LineChart trade_chart(RowKind k, const std::vector<Row>& rows) {
  LineChart c{std::string(k == RowKind::kLodBias ? "Level-of-detail bias" : "Sampling rate") +
                  ": render time against image error",
              "steady render time (ms per frame)",
              "image PSNR against the reference (dB)",
              false,
              false,
              {}};
  Series s{k == RowKind::kLodBias ? "lod-bias" : "samples per voxel", {}, {}};
  for (const Row& r : rows)
    if (r.kind == k && r.rotation && r.image_psnr_db && std::isfinite(*r.image_psnr_db)) {
      s.points.push_back({r.rotation->render.steady_ms, *r.image_psnr_db});
      s.labels.push_back(fmt("%g", r.parameter));
    }
  if (!s.points.empty()) c.series.push_back(s);
  return c;
}

}  // namespace

brickfmt::Result<std::vector<std::string>> write_plots(const std::string& dir, const RunInfo& info,
                                                       const std::vector<Row>& rows) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return brickfmt::io_error(dir + ": cannot create the directory: " + ec.message());
  std::vector<std::string> written;
  BrickSizeCharts b = brick_size_charts(info, rows);
  BRICKFMT_RETURN_IF_ERROR(emit_chart(dir, "size-vs-brick.png", std::move(b.size), &written));
  BRICKFMT_RETURN_IF_ERROR(emit_chart(dir, "render-vs-brick.png", std::move(b.render), &written));
  BRICKFMT_RETURN_IF_ERROR(emit_chart(dir, "build-vs-brick.png", std::move(b.build), &written));
  BRICKFMT_RETURN_IF_ERROR(emit_chart(dir, "read-vs-brick.png", std::move(b.read), &written));
  BRICKFMT_RETURN_IF_ERROR(emit_chart(dir, "ghost-overhead.png", ghost_chart(rows), &written));
  BRICKFMT_RETURN_IF_ERROR(emit_chart(dir, "lossy-size-vs-psnr.png", lossy_chart(rows), &written));
  BRICKFMT_RETURN_IF_ERROR(
      emit_chart(dir, "lod-bias-time-vs-psnr.png", trade_chart(RowKind::kLodBias, rows), &written));
  BRICKFMT_RETURN_IF_ERROR(emit_chart(dir, "rate-time-vs-psnr.png", trade_chart(RowKind::kRate, rows), &written));
  return written;
}

}  // namespace brickbench
