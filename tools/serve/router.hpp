// What each URL of brick-serve is: the mapping from a decoded request path to
// a Resource. No sockets here, so tests call it directly.
//
//   /                                      JSON index of the datasets and their URLs
//   /<name>.brick                          the file itself (Range, HEAD, ETag, ...)
//   /<name>/precomputed/info               Neuroglancer precomputed view (views/precomputed_view.hpp)
//   /<name>/precomputed/<level>/<x0>-<x1>_<y0>-<y1>_<z0>-<z1>
//   /<name>/zarr/.zgroup, .zattrs          OME-Zarr 0.4 view (views/zarr_view.hpp)
//   /<name>/zarr/<level>/.zarray, .zattrs
//   /<name>/zarr/<level>/<z>/<y>/<x>       (or <level>/0/<z>/<y>/<x> with components)
//   /web/...                               the static web root, with --web DIR
//   /_brick-serve/stats                    request and cache counters, JSON
#pragma once

#include <array>
#include <atomic>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "catalog.hpp"
#include "http/request_path.hpp"
#include "http/response_plan.hpp"
#include "web_root.hpp"

namespace brickserve {

inline constexpr const char* kReservedPrefix = "_brick-serve";
inline constexpr const char* kWebPrefix = "web";

struct ServerCounters {
  std::atomic<std::uint64_t> requests{0};
  std::atomic<std::uint64_t> chunk_requests{0};  // precomputed and zarr chunks
  std::atomic<std::uint64_t> file_requests{0};   // /<name>.brick
  std::atomic<std::uint64_t> bytes_sent{0};
  std::array<std::atomic<std::uint64_t>, 6> by_class{};  // 1xx .. 5xx
};

class Router {
 public:
  Router(const Catalog& catalog, const WebRoot* web, ServerCounters& counters)
      : catalog_(catalog), web_(web), counters_(counters) {}
  // `base_url`: "http://127.0.0.1:8080", for the absolute URLs in the index.
  void set_base_url(std::string base_url) { base_url_ = std::move(base_url); }
  const std::string& base_url() const { return base_url_; }
  Resource route(const SplitPath& path) const;
  // The index document (also what --json prints at start-up).
  nlohmann::json index() const;

 private:
  Resource dataset_resource(const Dataset& d, const SplitPath& path) const;
  Resource stats() const;
  const Catalog& catalog_;
  const WebRoot* web_;
  ServerCounters& counters_;
  std::string base_url_;
};

}  // namespace brickserve
