#include "response_plan.hpp"

#include "byte_ranges.hpp"
#include "gzip_codec.hpp"
#include "http_dates.hpp"

namespace brickserve {

namespace {

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t')) --b;
  return s.substr(a, b - a);
}

std::string lower(std::string s) {
  for (char& c : s) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return s;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t comma = s.find(',', start);
    const std::string item = trim(s.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string quoted(const std::string& etag) { return "\"" + etag + "\""; }

}  // namespace

Resource error_resource(int status, const std::string& message) {
  Resource r;
  r.status = status;
  r.content_type = "text/plain; charset=utf-8";
  r.body = std::make_shared<MemoryBody>(message + "\n");
  return r;
}

bool accepts_gzip(const std::string& accept_encoding) {
  for (const std::string& item : split_list(accept_encoding)) {
    const std::size_t semi = item.find(';');
    const std::string coding = lower(trim(item.substr(0, semi)));
    if (coding != "gzip" && coding != "x-gzip" && coding != "*") continue;
    if (semi == std::string::npos) return true;
    const std::string param = lower(trim(item.substr(semi + 1)));
    if (param.rfind("q=", 0) != 0) return true;
    const std::string q = param.substr(2);
    // q=0, q=0.0, q=0.00, q=0.000 refuse; any other weight accepts.
    return q.find_first_not_of("0.") != std::string::npos;
  }
  return false;
}

bool etag_list_matches(const std::string& if_none_match, const std::string& etag) {
  if (etag.empty()) return false;
  if (trim(if_none_match) == "*") return true;
  for (std::string tag : split_list(if_none_match)) {
    if (tag.rfind("W/", 0) == 0) tag = tag.substr(2);  // weak comparison
    if (tag == quoted(etag)) return true;
  }
  return false;
}

ResponsePlan plan_response(const RequestHeaders& request, Resource resource, const PlanOptions& options) {
  ResponsePlan plan;
  plan.status = resource.status;
  if (!resource.body) resource.body = std::make_shared<MemoryBody>("");
  const bool ok = resource.status == 200;
  const bool gzip = ok && resource.may_gzip && options.gzip_level > 0 && request.range.empty() &&
                    accepts_gzip(request.accept_encoding) && resource.body->size() > 0;
  // The gzip-coded body is another representation: it gets its own entity tag.
  std::string etag = resource.etag;
  if (gzip && !etag.empty()) etag += "-gzip";

  auto& h = plan.headers;
  h.emplace_back("Content-Type", resource.content_type);
  if (ok) {
    h.emplace_back("Accept-Ranges", "bytes");
    if (!etag.empty()) h.emplace_back("ETag", quoted(etag));
    if (resource.last_modified) h.emplace_back("Last-Modified", format_http_date(*resource.last_modified));
    if (resource.may_gzip) h.emplace_back("Vary", "Accept-Encoding");
  }
  for (auto& kv : resource.extra_headers) h.push_back(kv);
  if (!ok) {
    plan.segments.push_back({"", resource.body, 0, resource.body->size()});
    plan.content_length = resource.body->size();
    return plan;
  }

  // §13.2.2: If-None-Match, else If-Modified-Since; a match means 304 for GET and HEAD.
  bool not_modified = false;
  if (!request.if_none_match.empty()) {
    not_modified = etag_list_matches(request.if_none_match, etag);
  } else if (!request.if_modified_since.empty() && resource.last_modified) {
    const auto since = parse_http_date(request.if_modified_since);
    not_modified = since && *resource.last_modified <= *since;
  }
  if (not_modified) {
    plan.status = 304;
    std::erase_if(h, [](const auto& kv) { return kv.first == "Content-Type" || kv.first == "Accept-Ranges"; });
    return plan;
  }

  std::shared_ptr<const BodySource> body = resource.body;
  if (gzip) {
    const auto* mem = dynamic_cast<const MemoryBody*>(body.get());
    std::optional<std::string> z;
    if (mem) z = gzip_compress(mem->bytes(), options.gzip_level);
    if (z) {
      body = std::make_shared<MemoryBody>(std::move(*z));
      h.emplace_back("Content-Encoding", "gzip");
    } else if (!etag.empty()) {  // not compressed after all: the identity tag again
      for (auto& kv : h) {
        if (kv.first == "ETag") kv.second = quoted(resource.etag);
      }
    }
  }
  const std::uint64_t length = body->size();

  // Ranges apply to GET only (§14.2); If-Range (§13.1.5) keeps them only for
  // the same representation: a strong tag match, or the exact Last-Modified date.
  RangeDecision ranges;
  if (request.method == "GET" && !request.range.empty()) {
    bool honour = true;
    if (!request.if_range.empty()) {
      const std::string ir = trim(request.if_range);
      if (ir.front() == '"' || ir.rfind("W/", 0) == 0) {
        honour = !etag.empty() && ir == quoted(etag);
      } else {
        const auto when = parse_http_date(ir);
        honour = when && resource.last_modified && *when == *resource.last_modified;
      }
    }
    if (honour) ranges = decide_ranges(request.range, length);
  }

  if (ranges.kind == RangeDecision::kUnsatisfiable) {
    plan.status = 416;
    std::erase_if(h, [](const auto& kv) { return kv.first == "Content-Type"; });
    h.emplace_back("Content-Range", "bytes */" + std::to_string(length));
    h.emplace_back("Content-Type", "text/plain; charset=utf-8");
    plan.segments.push_back({"range not satisfiable\n", nullptr, 0, 0});
  } else if (ranges.kind == RangeDecision::kParts && ranges.parts.size() == 1) {
    const ByteRange& r = ranges.parts[0];
    plan.status = 206;
    h.emplace_back("Content-Range",
                   "bytes " + std::to_string(r.first) + "-" + std::to_string(r.last()) + "/" + std::to_string(length));
    plan.segments.push_back({"", body, r.first, r.length});
  } else if (ranges.kind == RangeDecision::kParts) {
    plan.status = 206;
    const std::string& b = options.multipart_boundary;
    for (auto& kv : h) {
      if (kv.first == "Content-Type") {
        const std::string part_type = kv.second;
        kv.second = "multipart/byteranges; boundary=" + b;
        for (std::size_t i = 0; i < ranges.parts.size(); ++i) {
          const ByteRange& r = ranges.parts[i];
          plan.segments.push_back({(i == 0 ? "--" : "\r\n--") + b + "\r\nContent-Type: " + part_type +
                                       "\r\nContent-Range: bytes " + std::to_string(r.first) + "-" +
                                       std::to_string(r.last()) + "/" + std::to_string(length) + "\r\n\r\n",
                                   nullptr, 0, 0});
          plan.segments.push_back({"", body, r.first, r.length});
        }
        plan.segments.push_back({"\r\n--" + b + "--\r\n", nullptr, 0, 0});
        break;
      }
    }
  } else {
    plan.segments.push_back({"", body, 0, length});
  }
  for (const Segment& s : plan.segments) plan.content_length += s.size();
  return plan;
}

}  // namespace brickserve
