// The --stats document: per frame, per view and overall numbers of a run.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "render_session.hpp"
#include "volume_setup.hpp"

namespace brickview {

nlohmann::json session_stats_json(const std::string& input, const OpenedVolume& volume, const RenderSettings& rs,
                                  const SessionOptions& so, const RenderSession& session,
                                  const std::vector<ViewRecord>& views, double total_ms);

}  // namespace brickview
