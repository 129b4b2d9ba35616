// brick-bench: sweeps brick size, codec, ghost width and layout on one input
// and measures what each setting costs and buys — storage, build, reads (I/O
// apart from decoding), ray-guided rendering through the viewer's library,
// small bricks served by the rebricker, lossy coding against lossless, and the
// level-of-detail bias and sampling rate against image error — then prints
// tables, writes CSV/JSON/PNG charts and recommends a setting.
#include <cmath>
#include <cstdio>

#include "atomic_output.hpp"
#include "bench_charts.hpp"
#include "bench_options.hpp"
#include "bench_results.hpp"
#include "bench_run.hpp"
#include "cli_common.hpp"
#include "cli_options.hpp"
#include "tool_main.hpp"

using namespace brickcli;
using namespace brickbench;

namespace {

constexpr const char* kTool = "brick-bench";

int fail(const brickfmt::Status& s) { return report_failure(kTool, s); }

std::string command_text(int argc, char** argv) {
  std::string command = kTool;
  for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  return command;
}

// The budgets against the smallest file and the fastest render of the lossless settings that converged.
brickfmt::Status apply_budgets(const BenchOutputs& out, BenchResults* r) {
  double smallest = INFINITY, fastest = INFINITY;
  for (const Row& row : r->rows)
    if (row.kind == RowKind::kGrid && row.rotation && row.rotation->render.converged) {
      smallest = std::min(smallest, double(row.file_bytes));
      fastest = std::min(fastest, row.rotation->render.steady_ms);
    }
  BRICKFMT_ASSIGN_OR_RETURN(const auto budgets, resolve_budgets(out, std::isfinite(smallest) ? smallest : 0,
                                                                std::isfinite(fastest) ? fastest : 0));
  r->info.size_budget = budgets.first;
  r->info.time_budget = budgets.second;
  return brickfmt::Status::ok();
}

int write_outputs(const BenchRequest& q, const BenchResults& r) {
  if (!q.out.csv.empty())
    if (auto s = write_file_atomically(q.out.csv, csv_text(r.rows)); !s) return fail(s);
  std::vector<std::string> charts;
  if (!q.out.plots.empty()) {
    auto w = write_plots(q.out.plots, r.info, r.rows);
    if (!w) return fail(w.status());
    charts = *w;
  }
  if (q.common.json) {
    nlohmann::json j = results_json(r.info, r.rows);
    j["plots"] = charts;
    print_json(j);
    return kExitOk;
  }
  print_tables(stdout, r.info, r.rows);
  if (!charts.empty()) {
    std::printf("\nCharts:");
    for (const auto& c : charts) std::printf(" %s", c.c_str());
    std::printf("\n");
  }
  return kExitOk;
}

int run(const BenchArgs& args, const std::string& command) {
  const auto request = resolve_request(args);
  if (!request) return fail(request.status());
  auto results = run_bench(*request, command);
  if (!results) {
    if (results.status().code() != brickfmt::ErrorCode::kCancelled) return fail(results.status());
    std::fprintf(stderr, "%s: interrupted\n", kTool);
    return kExitCancelled;
  }
  if (auto s = apply_budgets(request->out, &*results); !s) return fail(s);
  return write_outputs(*request, *results);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string command = command_text(argc, argv);
  return tool_main<BenchArgs>(
      argc, argv,
      "brick-bench: measure brick size, codec, ghost width, layout, lossy coding, level-of-detail bias and "
      "sampling rate on one volume (storage, build, read, render) and recommend a setting.",
      bench_help_footer(), add_bench_options, [&](const BenchArgs& args) { return run(args, command); });
}
