// What brick-bench measured, one row per setting, and its outputs: the
// terminal tables, CSV, JSON and the recommendation (the charts: bench_charts).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench_build.hpp"
#include "bench_read.hpp"
#include "bench_render.hpp"
#include "brickfmt/status.hpp"

namespace brickbench {

enum class RowKind { kGrid, kServed, kLossy, kLodBias, kRate };
const char* row_kind_name(RowKind k);

struct SequenceRow {
  SequenceResult render;
  std::optional<ReadResult> read;  // stored bricks only
};

struct Row {
  RowKind kind = RowKind::kGrid;
  std::string name;          // "b64 g1 lz4 hilbert", "b256→16 g1", "zfp:accuracy=0.01", "lod-bias 1"
  std::uint32_t brick = 0;   // stored inner size (x)
  std::uint32_t served = 0;  // served inner size (0: stored bricks)
  std::uint32_t ghost = 0;
  std::string codec, layout;
  double parameter = 0;  // lod-bias or rate
  std::optional<BuildResult> build;
  std::uint64_t file_bytes = 0, input_bytes = 0;
  double ghost_measured = 0, ghost_formula = 0;
  std::vector<std::uint64_t> level_bytes;  // stored bytes per level (payload)
  std::optional<SequenceRow> rotation, zoom;
  // lossy rows: against the lossless base; trade rows: image against the reference setting
  double decode_mb_s = 0;
  std::optional<double> data_max_abs, data_psnr_db, image_psnr_db;
};

struct RunInfo {
  std::string input, command, machine, started;
  std::string volume;  // "512x512x512 i16"
  std::uint32_t width = 0, height = 0, rotation_views = 0, zoom_views = 0, steady_frames = 0;
  std::string tf, base;
  bool cold_possible = false;
  std::string lossy_note;  // why lossy settings were skipped, if they were
  double size_budget = 0, time_budget = 0;
  std::string size_budget_text, time_budget_text;
};

void print_tables(std::FILE* out, const RunInfo& info, const std::vector<Row>& rows);
// The recommendation paragraph (also in JSON).
std::string recommendation_text(const RunInfo& info, const std::vector<Row>& rows);
std::string csv_text(const std::vector<Row>& rows);
nlohmann::json results_json(const RunInfo& info, const std::vector<Row>& rows);

}  // namespace brickbench
