#include "router.hpp"

namespace brickserve {

using namespace brickfmt;

namespace {

std::string fnv1a_hex(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

Resource json_resource(const nlohmann::json& j) {
  Resource r;
  r.content_type = "application/json";
  r.body = std::make_shared<MemoryBody>(j.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  r.may_gzip = true;
  return r;
}

// A virtual resource of a dataset: its entity tag is the file's plus the path,
// so it changes exactly when the file does.
Resource virtual_resource(const Dataset& d, const std::string& key, Resource r) {
  r.etag = d.etag_base + "-" + fnv1a_hex(key);
  r.last_modified = d.mtime;
  return r;
}

// Library messages name the file by its path; a response names it by its URL name.
Resource failure(const Dataset& d, const Status& s) {
  std::string m = s.message();
  for (std::size_t at; (at = m.find(d.path)) != std::string::npos;) m.replace(at, d.path.size(), d.name + ".brick");
  const int status = s.code() == ErrorCode::kInvalidArgument ? 404 : 500;
  return error_resource(status, m);
}

Resource chunk_resource(const Dataset& d, const std::string& key, Result<std::string> bytes) {
  if (!bytes) return failure(d, bytes.status());
  Resource r;
  r.body = std::make_shared<MemoryBody>(std::move(*bytes));
  r.may_gzip = true;
  return virtual_resource(d, key, std::move(r));
}

}  // namespace

nlohmann::json Router::index() const {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& d : catalog_.datasets()) {
    const std::string base = base_url_ + "/" + d->name;
    const FileDescription& desc = d->reader->description();
    list.push_back({{"name", d->name},
                    {"file", base + ".brick"},
                    {"precomputed", base + "/precomputed"},
                    {"zarr", base + "/zarr"},
                    {"neuroglancer", "precomputed://" + base + "/precomputed"},
                    {"neuroglancer_zarr", "zarr://" + base + "/zarr"},
                    {"dims", {desc.volume.dims[0], desc.volume.dims[1], desc.volume.dims[2]}},
                    {"type", voxel_type_name(desc.volume.type)},
                    {"components", desc.volume.components},
                    {"levels", d->reader->level_count()},
                    {"warnings", d->precomputed->warnings()}});
    if (web_ && web_->has_viewer()) list.back()["viewer"] = base_url_ + "/web/viewer/?url=/" + d->name + ".brick";
  }
  nlohmann::json j = {{"url", base_url_ + "/"}, {"datasets", std::move(list)}};
  if (web_) j["web"] = base_url_ + "/web/";
  return j;
}

Resource Router::stats() const {
  nlohmann::json sets = nlohmann::json::array();
  for (const auto& d : catalog_.datasets()) {
    const CacheCounters c = d->cache->counters();
    sets.push_back({{"name", d->name},
                    {"cache_hits", c.hits},
                    {"cache_misses", c.misses},
                    {"bricks_decoded", c.misses},
                    {"stored_bytes_read", c.bytes_read},
                    {"resident_bytes", d->cache->resident_bytes()},
                    {"resident_bricks", d->cache->resident_bricks()},
                    {"evictions", c.evictions}});
  }
  nlohmann::json classes = nlohmann::json::object();
  for (int i = 1; i <= 5; ++i) classes[std::to_string(i) + "xx"] = counters_.by_class[i].load();
  Resource r = json_resource({{"requests", counters_.requests.load()},
                              {"chunk_requests", counters_.chunk_requests.load()},
                              {"file_requests", counters_.file_requests.load()},
                              {"bytes_sent", counters_.bytes_sent.load()},
                              {"status", classes},
                              {"datasets", sets}});
  r.extra_headers.emplace_back("Cache-Control", "no-store");
  return r;
}

Resource Router::route(const SplitPath& path) const {
  if (path.error) return error_resource(path.error->status, path.error->message);
  const auto& seg = path.segments;
  if (seg.empty()) return json_resource(index());
  if (seg[0] == kReservedPrefix) {
    if (seg.size() == 2 && seg[1] == "stats") return stats();
    return error_resource(404, "not found");
  }
  if (seg[0] == kWebPrefix && web_) {
    return web_->get(std::vector<std::string>(seg.begin() + 1, seg.end()), path.trailing_slash);
  }
  if (seg.size() == 1 && seg[0].size() > 6 && seg[0].ends_with(".brick")) {
    const Dataset* d = catalog_.find(seg[0].substr(0, seg[0].size() - 6));
    if (!d) return error_resource(404, "no such file");
    counters_.file_requests++;
    Resource r;
    r.body = std::make_shared<FileBody>(d->fd, d->size);
    r.etag = d->etag_base;
    r.last_modified = d->mtime;
    return r;
  }
  const Dataset* d = catalog_.find(seg[0]);
  if (!d) return error_resource(404, "no such dataset");
  return dataset_resource(*d, path);
}

Resource Router::dataset_resource(const Dataset& d, const SplitPath& path) const {
  const auto& seg = path.segments;
  std::string key;
  for (std::size_t i = 1; i < seg.size(); ++i) key += "/" + seg[i];
  if (seg.size() >= 3 && seg[1] == "precomputed") {
    const PrecomputedView& v = *d.precomputed;
    if (seg.size() == 3 && seg[2] == "info") return virtual_resource(d, key, json_resource(v.info()));
    if (seg.size() == 4) {
      const auto level = v.parse_scale_key(seg[2]);
      if (!level) return error_resource(404, "no such scale");
      const auto pos = v.parse_chunk_name(*level, seg[3]);
      if (!pos) return error_resource(404, "no such chunk");
      counters_.chunk_requests++;
      return chunk_resource(d, key, v.chunk(*d.cache, *level, *pos));
    }
  } else if (seg.size() >= 3 && seg[1] == "zarr") {
    const ZarrView& v = *d.zarr;
    if (seg.size() == 3 && seg[2] == ".zgroup") return virtual_resource(d, key, json_resource(v.zgroup()));
    if (seg.size() == 3 && seg[2] == ".zattrs") return virtual_resource(d, key, json_resource(v.zattrs()));
    const auto level = d.precomputed->parse_scale_key(seg[2]);
    if (!level) return error_resource(404, "no such array");
    if (seg.size() == 4 && seg[3] == ".zarray") return virtual_resource(d, key, json_resource(v.zarray(*level)));
    if (seg.size() == 4 && seg[3] == ".zattrs") return virtual_resource(d, key, json_resource(v.array_zattrs()));
    const auto pos = v.parse_chunk_key(*level, std::vector<std::string>(seg.begin() + 3, seg.end()));
    if (!pos) return error_resource(404, "no such chunk");
    counters_.chunk_requests++;
    return chunk_resource(d, key, v.chunk(*d.cache, *level, *pos));
  }
  return error_resource(404, "not found");
}

}  // namespace brickserve
