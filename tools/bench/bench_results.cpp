#include "bench_results.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "bench_metrics.hpp"
#include "bench_text.hpp"
#include "enum_names.hpp"

namespace brickbench {
namespace {

constexpr brickcli::EnumName<RowKind> kRowKindNames[] = {{RowKind::kGrid, "grid"},
                                                         {RowKind::kServed, "served"},
                                                         {RowKind::kLossy, "lossy"},
                                                         {RowKind::kLodBias, "lod-bias"},
                                                         {RowKind::kRate, "rate"}};

std::string db(std::optional<double> v) {
  if (!v) return "";
  return std::isinf(*v) ? "inf" : fmt("%.1f", *v);
}
nlohmann::json jnum(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf"));
}
nlohmann::json jopt(std::optional<double> v) { return v ? jnum(*v) : nlohmann::json(nullptr); }

std::vector<Candidate> candidates(const std::vector<Row>& rows, std::vector<std::size_t>* index) {
  std::vector<Candidate> c;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (rows[i].kind == RowKind::kGrid && rows[i].rotation && rows[i].rotation->render.converged) {
      c.push_back({rows[i].name, double(rows[i].file_bytes), rows[i].rotation->render.steady_ms});
      index->push_back(i);
    }
  return c;
}

void print_rule(std::FILE* out, int n) {
  std::fputs("|", out);
  for (int i = 0; i < n; ++i) std::fputs(i == 0 ? "---|" : "---:|", out);
  std::fputs("\n", out);
}

nlohmann::json sequence_json(const SequenceRow& s) {
  nlohmann::json j{{"steady_ms", s.render.steady_ms},         {"frames_per_view", s.render.frames_per_view},
                   {"converge_ms", s.render.converge_ms},     {"working_set_bytes", s.render.working_set_bytes},
                   {"dataset_bytes", s.render.dataset_bytes}, {"converged", s.render.converged},
                   {"bricks_paged", s.render.bricks.size()}};
  if (s.read)
    j["read"] = {{"bricks", s.read->bricks},
                 {"stored_bytes", s.read->stored_bytes},
                 {"decoded_bytes", s.read->decoded_bytes},
                 {"cold", s.read->cold},
                 {"resident_after_drop", s.read->resident_after_drop},
                 {"io_cold_ms", s.read->io_cold_ms},
                 {"io_warm_ms", s.read->io_warm_ms},
                 {"read_decode_ms", s.read->read_decode_ms},
                 {"decode_ms", s.read->decode_ms()}};
  return j;
}

}  // namespace

const char* row_kind_name(RowKind k) { return brickcli::name_of(kRowKindNames, k); }

namespace {

double ratio(const Row& r) { return r.file_bytes ? double(r.input_bytes) / double(r.file_bytes) : 0; }

// "### title", then a Markdown table header of `columns` columns (the first left-aligned).
void print_table_head(std::FILE* out, const std::string& title, const char* header, int columns) {
  std::fprintf(out, "\n### %s\n\n%s\n", title.c_str(), header);
  print_rule(out, columns);
}

void print_storage_table(std::FILE* out, const std::vector<Row>& rows) {
  print_table_head(out, "Storage and build (Fig. 3.6, 3.8)",
                   "| setting | stored MiB | ratio | ghost overhead measured | formula ((b+2g)/b)^3 | build s | MB/s | "
                   "peak RSS MiB | per-level MiB (0, 1, ...) |",
                   9);
  for (const Row& r : rows) {
    if (r.kind != RowKind::kGrid && r.kind != RowKind::kLossy) continue;
    std::string levels;
    for (std::size_t k = 0; k < r.level_bytes.size(); ++k)
      levels += (k ? " " : "") + fmt(r.level_bytes[k] >= 0.1 * kMiB ? "%.1f" : "%.3f", double(r.level_bytes[k]) / kMiB);
    const BuildResult b = r.build.value_or(BuildResult{});
    std::fprintf(out, "| %s | %.2f | %.2f | %.3f | %.3f | %.2f | %.0f | %.0f | %s |\n", r.name.c_str(),
                 double(r.file_bytes) / kMiB, ratio(r), r.ghost_measured, r.ghost_formula, b.seconds,
                 b.seconds > 0 ? double(b.input_bytes) / b.seconds / 1e6 : 0, double(b.peak_rss_bytes) / kMiB,
                 levels.c_str());
  }
}

void print_read_table(std::FILE* out, const RunInfo& info, const std::vector<Row>& rows) {
  print_table_head(
      out, "Read: every brick the renderer paged, I/O apart from decoding (Fig. 3.7)",
      (std::string("Page cache ") +
       (info.cold_possible ? "dropped before the cold pass (fdatasync + posix_fadvise DONTNEED, checked with mincore)"
                           : "could NOT be dropped on this machine: the cold column is empty") +
       ".\n\n| setting | path | bricks | stored MiB | decoded MiB | I/O cold ms | I/O warm ms | decode ms | "
       "read+decode ms |")
          .c_str(),
      9);
  for (const Row& r : rows) {
    if (r.kind != RowKind::kGrid) continue;
    using Entry = std::pair<const char*, const std::optional<SequenceRow>*>;
    for (const auto& [name, s] : {Entry{"rotation", &r.rotation}, Entry{"zoom-in", &r.zoom}}) {
      if (!*s || !(*s)->read) continue;
      const ReadResult& x = *(*s)->read;
      std::fprintf(out, "| %s | %s | %llu | %.2f | %.2f | %s | %.1f | %.1f | %.1f |\n", r.name.c_str(), name,
                   (unsigned long long)x.bricks, double(x.stored_bytes) / kMiB, double(x.decoded_bytes) / kMiB,
                   x.cold ? fmt("%.1f", x.io_cold_ms).c_str() : "", x.io_warm_ms, x.decode_ms(), x.read_decode_ms);
    }
  }
}

// "MiB (percent of the data)" of a sequence's working set.
std::string working_set_text(const SequenceResult& s) {
  return fmt("%.1f", double(s.working_set_bytes) / kMiB) + " (" +
         fmt("%.1f", s.dataset_bytes ? 100.0 * double(s.working_set_bytes) / double(s.dataset_bytes) : 0) + "%)";
}

void print_render_table(std::FILE* out, const std::vector<Row>& rows) {
  print_table_head(out, "Render (Table 3.1, Fig. 3.4, 3.5)",
                   "| setting | bricks | rotation ms/frame | frames to converge | converge ms | working set MiB (% of "
                   "data) | zoom-in ms/frame | frames to converge | converge ms | working set MiB (% of data) |",
                   10);
  for (const Row& r : rows) {
    if (r.kind != RowKind::kGrid && r.kind != RowKind::kServed) continue;
    if (!r.rotation || !r.zoom) continue;
    const SequenceResult& a = r.rotation->render;
    const SequenceResult& z = r.zoom->render;
    std::fprintf(out, "| %s | %s | %.1f%s | %.1f | %.0f | %s | %.1f%s | %.1f | %.0f | %s |\n", r.name.c_str(),
                 r.served ? ("served " + std::to_string(r.served) + "^3").c_str() : "stored", a.steady_ms,
                 a.converged ? "" : " (not converged)", a.frames_per_view, a.converge_ms, working_set_text(a).c_str(),
                 z.steady_ms, z.converged ? "" : " (not converged)", z.frames_per_view, z.converge_ms,
                 working_set_text(z).c_str());
  }
}

void print_lossy_table(std::FILE* out, const RunInfo& info, const std::vector<Row>& rows) {
  const bool any_lossy = std::any_of(rows.begin(), rows.end(), [](const Row& r) { return r.kind == RowKind::kLossy; });
  const std::string title = "Lossy against lossless (`" + info.base + "`)";
  if (!any_lossy) {
    std::fprintf(out, "\n### %s\n\n%s\n", title.c_str(), info.lossy_note.c_str());
    return;
  }
  print_table_head(
      out, title,
      "| setting | stored MiB | ratio | decode MB/s (level 0) | max abs error | data PSNR dB | image PSNR dB |", 7);
  for (const Row& r : rows) {
    if (r.kind == RowKind::kGrid && r.name == info.base)
      std::fprintf(out, "| %s (lossless) | %.2f | %.2f | %.0f | 0 | inf | inf |\n", r.name.c_str(),
                   double(r.file_bytes) / kMiB, ratio(r), r.decode_mb_s);
    if (r.kind != RowKind::kLossy) continue;
    std::fprintf(out, "| %s | %.2f | %.2f | %.0f | %s | %s | %s |\n", r.name.c_str(), double(r.file_bytes) / kMiB,
                 ratio(r), r.decode_mb_s, r.data_max_abs ? fmt("%.4g", *r.data_max_abs).c_str() : "",
                 db(r.data_psnr_db).c_str(), db(r.image_psnr_db).c_str());
  }
}

void print_trade_table(std::FILE* out, const RunInfo& info, const std::vector<Row>& rows) {
  print_table_head(
      out,
      "Speed against image error: level-of-detail bias and sampling rate (first rotation view of `" + info.base + "`)",
      "| trade | value | ms/frame | frames to converge | working set MiB | image PSNR dB |", 6);
  for (const Row& r : rows) {
    if (r.kind != RowKind::kLodBias && r.kind != RowKind::kRate) continue;
    if (!r.rotation) continue;
    const SequenceResult& a = r.rotation->render;
    std::fprintf(out, "| %s | %g | %.1f | %.1f | %.1f | %s |\n", row_kind_name(r.kind), r.parameter, a.steady_ms,
                 a.frames_per_view, double(a.working_set_bytes) / kMiB, db(r.image_psnr_db).c_str());
  }
}

}  // namespace

void print_tables(std::FILE* out, const RunInfo& info, const std::vector<Row>& rows) {
  std::fprintf(out, "## brick-bench: `%s` (%s)\n\n", info.input.c_str(), info.volume.c_str());
  std::fprintf(out,
               "`%s`\n\n%s, %s. Renders %ux%u, transfer function `%s`, DVR, rotation of %u views, zoom-in of %u views "
               "(zoom 0.5 to 4), steady time = median of %u re-renders per view with its bricks resident, median over "
               "the views.\n",
               info.command.c_str(), info.machine.c_str(), info.started.c_str(), info.width, info.height,
               info.tf.c_str(), info.rotation_views, info.zoom_views, info.steady_frames);
  print_storage_table(out, rows);
  print_read_table(out, info, rows);
  print_render_table(out, rows);
  print_lossy_table(out, info, rows);
  print_trade_table(out, info, rows);
  std::fprintf(out, "\n### Recommendation\n\n%s\n", recommendation_text(info, rows).c_str());
}

std::string recommendation_text(const RunInfo& info, const std::vector<Row>& rows) {
  std::vector<std::size_t> index;
  const std::vector<Candidate> c = candidates(rows, &index);
  if (c.empty()) return "No lossless setting rendered to convergence: nothing to recommend.";
  const Recommendation r = recommend(c, info.size_budget, info.time_budget);
  std::ostringstream s;
  s << "Among the lossless settings (stored bricks, rotation steady time):\n";
  s << "- fastest render within the size budget (" << info.size_budget_text << " = "
    << fmt("%.2f", info.size_budget / kMiB) << " MiB): ";
  if (r.fastest_within_size) {
    const Candidate& x = c[*r.fastest_within_size];
    s << "**" << x.name << "**, " << fmt("%.1f", x.render_ms) << " ms/frame, " << fmt("%.2f", x.file_bytes / kMiB)
      << " MiB\n";
  } else {
    s << "none fits\n";
  }
  s << "- smallest file within the time budget (" << info.time_budget_text << " = " << fmt("%.1f", info.time_budget)
    << " ms/frame): ";
  if (r.smallest_within_time) {
    const Candidate& x = c[*r.smallest_within_time];
    s << "**" << x.name << "**, " << fmt("%.2f", x.file_bytes / kMiB) << " MiB, " << fmt("%.1f", x.render_ms)
      << " ms/frame\n";
  } else {
    s << "none is fast enough\n";
  }
  std::optional<std::size_t> best_served;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (rows[i].kind == RowKind::kServed && rows[i].rotation && rows[i].rotation->render.converged &&
        (!best_served || rows[i].rotation->render.steady_ms < rows[*best_served].rotation->render.steady_ms))
      best_served = i;
  if (best_served)
    s << "- served by the rebricker: " << rows[*best_served].name << " renders at "
      << fmt("%.1f", rows[*best_served].rotation->render.steady_ms) << " ms/frame from the large stored bricks\n";
  return s.str();
}

std::string csv_text(const std::vector<Row>& rows) {
  std::ostringstream s;
  s << "kind,name,brick,served,ghost,codec,layout,parameter,file_bytes,input_bytes,ratio,ghost_measured,ghost_formula,"
       "build_s,build_mb_s,peak_rss_bytes,level_bytes,rot_steady_ms,rot_frames_per_view,rot_converge_ms,rot_working_"
       "set_bytes,"
       "rot_dataset_bytes,rot_converged,rot_read_bricks,rot_stored_bytes,rot_io_cold_ms,rot_io_warm_ms,rot_decode_ms,"
       "zoom_steady_ms,zoom_frames_per_view,zoom_converge_ms,zoom_working_set_bytes,zoom_converged,zoom_read_bricks,"
       "zoom_stored_bytes,zoom_io_cold_ms,zoom_io_warm_ms,zoom_decode_ms,decode_mb_s,data_max_abs,data_psnr_db,image_"
       "psnr_db\n";
  auto opt = [](std::optional<double> v) {
    return v ? (std::isinf(*v) ? std::string("inf") : fmt("%.6g", *v)) : std::string();
  };
  for (const Row& r : rows) {
    std::string levels;
    for (std::size_t k = 0; k < r.level_bytes.size(); ++k) levels += (k ? ";" : "") + std::to_string(r.level_bytes[k]);
    s << row_kind_name(r.kind) << ",\"" << r.name << "\"," << r.brick << "," << r.served << "," << r.ghost << ","
      << r.codec << "," << r.layout << "," << r.parameter << "," << r.file_bytes << "," << r.input_bytes << ","
      << (r.file_bytes ? fmt("%.4f", ratio(r)) : "") << "," << fmt("%.5f", r.ghost_measured) << ","
      << fmt("%.5f", r.ghost_formula) << ",";
    if (r.build)
      s << fmt("%.4f", r.build->seconds) << ","
        << fmt("%.2f", r.build->seconds > 0 ? double(r.build->input_bytes) / r.build->seconds / 1e6 : 0) << ","
        << r.build->peak_rss_bytes;
    else
      s << ",,";
    s << "," << levels;
    for (const auto* seq : {&r.rotation, &r.zoom}) {
      if (!*seq) {
        s << (seq == &r.rotation ? ",,,,,,,,,,," : ",,,,,,,,,,");
        continue;
      }
      const SequenceResult& q = (*seq)->render;
      s << "," << fmt("%.3f", q.steady_ms) << "," << fmt("%.2f", q.frames_per_view) << "," << fmt("%.1f", q.converge_ms)
        << "," << q.working_set_bytes;
      if (seq == &r.rotation) s << "," << q.dataset_bytes;
      s << "," << (q.converged ? 1 : 0);
      if ((*seq)->read) {
        const ReadResult& x = *(*seq)->read;
        s << "," << x.bricks << "," << x.stored_bytes << "," << (x.cold ? fmt("%.3f", x.io_cold_ms) : "") << ","
          << fmt("%.3f", x.io_warm_ms) << "," << fmt("%.3f", x.decode_ms());
      } else {
        s << ",,,,,";
      }
    }
    s << "," << (r.decode_mb_s > 0 ? fmt("%.1f", r.decode_mb_s) : "") << "," << opt(r.data_max_abs) << ","
      << opt(r.data_psnr_db) << "," << opt(r.image_psnr_db) << "\n";
  }
  return s.str();
}

nlohmann::json results_json(const RunInfo& info, const std::vector<Row>& rows) {
  nlohmann::json j;
  j["input"] = info.input;
  j["volume"] = info.volume;
  j["command"] = info.command;
  j["machine"] = info.machine;
  j["started"] = info.started;
  j["render"] = {{"width", info.width},
                 {"height", info.height},
                 {"tf", info.tf},
                 {"rotation_views", info.rotation_views},
                 {"zoom_views", info.zoom_views},
                 {"steady_frames", info.steady_frames}};
  j["page_cache_dropped"] = info.cold_possible;
  j["base"] = info.base;
  if (!info.lossy_note.empty()) j["lossy_note"] = info.lossy_note;
  nlohmann::json jr = nlohmann::json::array();
  for (const Row& r : rows) {
    nlohmann::json x{{"kind", row_kind_name(r.kind)},
                     {"name", r.name},
                     {"brick", r.brick},
                     {"served", r.served},
                     {"ghost", r.ghost},
                     {"codec", r.codec},
                     {"layout", r.layout},
                     {"parameter", r.parameter},
                     {"file_bytes", r.file_bytes},
                     {"input_bytes", r.input_bytes},
                     {"ghost_overhead_measured", r.ghost_measured},
                     {"ghost_overhead_formula", r.ghost_formula},
                     {"level_bytes", r.level_bytes},
                     {"decode_mb_s", r.decode_mb_s},
                     {"data_max_abs", jopt(r.data_max_abs)},
                     {"data_psnr_db", jopt(r.data_psnr_db)},
                     {"image_psnr_db", jopt(r.image_psnr_db)}};
    if (r.build)
      x["build"] = {{"seconds", r.build->seconds},
                    {"input_bytes", r.build->input_bytes},
                    {"peak_rss_bytes", r.build->peak_rss_bytes},
                    {"bricks", r.build->bricks},
                    {"constant_bricks", r.build->constant_bricks}};
    if (r.rotation) x["rotation"] = sequence_json(*r.rotation);
    if (r.zoom) x["zoom"] = sequence_json(*r.zoom);
    jr.push_back(x);
  }
  j["rows"] = jr;
  std::vector<std::size_t> index;
  const std::vector<Candidate> c = candidates(rows, &index);
  const Recommendation rec = recommend(c, info.size_budget, info.time_budget);
  j["recommendation"] = {
      {"size_budget_bytes", info.size_budget},
      {"time_budget_ms", info.time_budget},
      {"fastest_within_size",
       rec.fastest_within_size ? nlohmann::json(c[*rec.fastest_within_size].name) : nlohmann::json(nullptr)},
      {"smallest_within_time",
       rec.smallest_within_time ? nlohmann::json(c[*rec.smallest_within_time].name) : nlohmann::json(nullptr)},
      {"text", recommendation_text(info, rows)}};
  return j;
}

}  // namespace brickbench
