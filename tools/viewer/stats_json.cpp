#include "stats_json.hpp"

#include <algorithm>

#include "render_names.hpp"

namespace brickview {
namespace {

using nlohmann::json;

json vec(const brickfmt::Vec3u& v) { return json::array({v[0], v[1], v[2]}); }

json dataset_json(const OpenedVolume& volume) {
  const brickfmt::BrickSource& src = *volume.source;
  const brickfmt::FileDescription& d = src.description();
  json levels = json::array();
  for (std::size_t k = 0; k < src.level_count(); ++k)
    levels.push_back({{"dims", vec(src.level(k).dims)}, {"brick_grid", vec(src.level(k).brick_grid)}});
  return {{"dims", vec(d.volume.dims)},
          {"type", brickfmt::voxel_type_name(d.volume.type)},
          {"components", d.volume.components},
          {"stored_brick_inner", vec(d.brick_inner)},
          {"stored_ghost", d.ghost},
          {"served_brick_inner", vec(src.brick_inner())},
          {"served_ghost", src.ghost()},
          {"served_by_rebricker", volume.served_by_rebricker()},
          {"levels", levels},
          {"file_bytes", volume.reader->file_bytes()}};
}

json settings_json(const RenderSettings& rs, const SessionOptions& so) {
  return {{"mode", brickcli::name_of(kRenderModeNames, rs.mode)},
          {"shading", rs.shading},
          {"rate", rs.rate},
          {"lod_bias", rs.lod_bias},
          {"early_termination", rs.early_termination},
          {"strategy", brickcli::name_of(kRequestStrategyNames, so.strategy)},
          {"policy", brickcli::name_of(kCachePolicyNames, so.policy)},
          {"pool_bytes", so.pool_bytes},
          {"missing_capacity", so.missing_capacity},
          {"component", rs.component}};
}

json frame_json(const FrameRecord& f) {
  return {{"view", f.view},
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
          {"pool_bricks", f.pool_bricks}};
}

json view_json(const ViewRecord& v) {
  return {{"view", v.view},
          {"azimuth", v.camera.azimuth_deg},
          {"elevation", v.camera.elevation_deg},
          {"zoom", v.camera.zoom},
          {"frames", v.frames},
          {"converged", v.converged},
          {"ms", v.ms},
          {"samples", v.samples},
          {"working_set_bricks", v.working_set_bricks},
          {"working_set_bytes", v.working_set_bytes},
          {"steady_ms", v.steady_ms}};
}

// Paging over the whole run; the pinned coarsest level counts as paged before the first frame.
struct PagingTotals {
  std::uint64_t bytes_read = 0, bytes_decoded = 0, paged = 0, evicted = 0;
};
PagingTotals paging_totals(const RenderSession& session) {
  PagingTotals t{session.pinned().bytes_read, session.pinned().bytes_decoded, session.pinned().paged, 0};
  for (const FrameRecord& f : session.frames()) {
    t.bytes_read += f.page.bytes_read;
    t.bytes_decoded += f.page.bytes_decoded;
    t.paged += f.page.paged;
    t.evicted += f.page.evicted;
  }
  return t;
}

json overall_json(const RenderSession& session, const std::vector<ViewRecord>& views, double total_ms) {
  std::uint32_t most_frames = 0, total_frames = 0;
  bool all = true;
  for (const ViewRecord& v : views) {
    most_frames = std::max(most_frames, v.frames);
    total_frames += v.frames;
    all = all && v.converged;
  }
  const brickfmt::BrickPool& pool = session.pool();
  const std::uint64_t ws_bricks = pool.touched_bricks(), ws_bytes = pool.touched_bytes();
  const std::uint64_t all_bricks = pool.total_bricks(), all_bytes = pool.total_bytes();
  const PagingTotals t = paging_totals(session);
  return {{"views", views.size()},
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
          {"bricks_paged", t.paged},
          {"bricks_evicted", t.evicted},
          {"bytes_read", t.bytes_read},
          {"bytes_decoded", t.bytes_decoded}};
}

}  // namespace

nlohmann::json session_stats_json(const std::string& input, const OpenedVolume& volume, const RenderSettings& rs,
                                  const SessionOptions& so, const RenderSession& session,
                                  const std::vector<ViewRecord>& views, double total_ms) {
  json frames = json::array(), jviews = json::array();
  for (const FrameRecord& f : session.frames()) frames.push_back(frame_json(f));
  for (const ViewRecord& v : views) jviews.push_back(view_json(v));
  return json{{"input", input},
              {"dataset", dataset_json(volume)},
              {"settings", settings_json(rs, so)},
              {"views", jviews},
              {"frames", frames},
              {"overall", overall_json(session, views, total_ms)}};
}

}  // namespace brickview
