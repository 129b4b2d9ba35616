#include "stats_json.hpp"

#include <algorithm>

namespace brickview {

nlohmann::json session_stats_json(const std::string& input, const OpenedVolume& volume, const RenderSettings& rs,
                                  const SessionOptions& so, const RenderSession& session,
                                  const std::vector<ViewRecord>& views, double total_ms) {
  using nlohmann::json;
  const brickfmt::BrickSource& src = *volume.source;
  const brickfmt::FileDescription& d = src.description();
  const brickfmt::BrickPool& pool = session.pool();
  auto vec = [](const brickfmt::Vec3u& v) { return json::array({v[0], v[1], v[2]}); };
  json levels = json::array();
  for (std::size_t k = 0; k < src.level_count(); ++k)
    levels.push_back({{"dims", vec(src.level(k).dims)}, {"brick_grid", vec(src.level(k).brick_grid)}});
  json dataset{{"dims", vec(d.volume.dims)},
               {"type", brickfmt::voxel_type_name(d.volume.type)},
               {"components", d.volume.components},
               {"stored_brick_inner", vec(d.brick_inner)},
               {"stored_ghost", d.ghost},
               {"served_brick_inner", vec(src.brick_inner())},
               {"served_ghost", src.ghost()},
               {"served_by_rebricker", volume.served_by_rebricker()},
               {"levels", levels},
               {"file_bytes", volume.reader->file_bytes()}};
  const char* modes[] = {"dvr", "mip", "iso"};
  json settings{{"mode", modes[static_cast<int>(rs.mode)]},
                {"shading", rs.shading},
                {"rate", rs.rate},
                {"lod_bias", rs.lod_bias},
                {"early_termination", rs.early_termination},
                {"strategy", so.strategy == RequestStrategy::kGreedy ? "greedy" : "global"},
                {"policy", so.policy == brickfmt::CachePolicy::kLru ? "lru" : "frame-aware"},
                {"pool_bytes", so.pool_bytes},
                {"missing_capacity", so.missing_capacity},
                {"component", rs.component}};
  json frames = json::array();
  // The pinned coarsest level counts as paged before the first frame.
  std::uint64_t bytes_read = session.pinned().bytes_read, bytes_decoded = session.pinned().bytes_decoded,
                paged = session.pinned().paged, evicted = 0;
  for (const FrameRecord& f : session.frames()) {
    bytes_read += f.page.bytes_read;
    bytes_decoded += f.page.bytes_decoded;
    paged += f.page.paged;
    evicted += f.page.evicted;
    frames.push_back({{"view", f.view},
                      {"frame", f.frame},
                      {"render_ms", f.render_ms},
                      {"page_ms", f.page_ms},
                      {"rays", f.rays.rays},
                      {"samples", f.rays.samples},
                      {"bricks_skipped", f.rays.bricks_skipped},
                      {"rays_missing", f.rays.rays_missing},
                      {"reports", f.rays.reports},
                      {"report_failures", f.rays.report_failures},
                      {"bricks_requested", f.requested},
                      {"bricks_paged", f.page.paged},
                      {"bricks_evicted", f.page.evicted},
                      {"bricks_deferred", f.page.deferred},
                      {"bytes_read", f.page.bytes_read},
                      {"bytes_decoded", f.page.bytes_decoded},
                      {"pool_bytes", f.pool_bytes},
                      {"pool_bricks", f.pool_bricks}});
  }
  json jviews = json::array();
  std::uint32_t most_frames = 0, total_frames = 0;
  bool all = true;
  for (const ViewRecord& v : views) {
    most_frames = std::max(most_frames, v.frames);
    total_frames += v.frames;
    all = all && v.converged;
    jviews.push_back({{"view", v.view},
                      {"azimuth", v.camera.azimuth_deg},
                      {"elevation", v.camera.elevation_deg},
                      {"zoom", v.camera.zoom},
                      {"frames", v.frames},
                      {"converged", v.converged},
                      {"ms", v.ms},
                      {"samples", v.samples},
                      {"working_set_bricks", v.working_set_bricks},
                      {"working_set_bytes", v.working_set_bytes},
                      {"steady_ms", v.steady_ms}});
  }
  const std::uint64_t ws_bricks = pool.touched_bricks(), ws_bytes = pool.touched_bytes();
  const std::uint64_t all_bricks = pool.total_bricks(), all_bytes = pool.total_bytes();
  json overall{{"views", views.size()},
               {"frames", total_frames},
               {"max_frames_to_convergence", most_frames},
               {"converged", all},
               {"ms", total_ms},
               {"working_set_bricks", ws_bricks},
               {"working_set_bytes", ws_bytes},
               {"dataset_bricks", all_bricks},
               {"dataset_bytes", all_bytes},
               {"working_set_fraction_bricks", all_bricks ? double(ws_bricks) / double(all_bricks) : 0.0},
               {"working_set_fraction_bytes", all_bytes ? double(ws_bytes) / double(all_bytes) : 0.0},
               {"bricks_pinned", session.pinned().paged},
               {"bricks_paged", paged},
               {"bricks_evicted", evicted},
               {"bytes_read", bytes_read},
               {"bytes_decoded", bytes_decoded}};
  return json{{"input", input},  {"dataset", dataset}, {"settings", settings},
              {"views", jviews}, {"frames", frames},   {"overall", overall}};
}

}  // namespace brickview
