// From a resource and the request's headers to exactly what goes on the wire:
// status, headers, and the body as a list of segments (literal text or a
// slice of the resource). Implements the parts of HTTP/1.1 semantics a
// read-only range server needs (RFC 9110): conditional requests (§13:
// If-None-Match, If-Modified-Since, If-Range), byte ranges (§14: 206, 416,
// multipart/byteranges), HEAD, and gzip content coding of in-memory
// resources when the client accepts it. Pure — the HTTP library only copies
// the plan out — so every rule has a unit test without sockets.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "body_source.hpp"

namespace brickserve {

using HeaderList = std::vector<std::pair<std::string, std::string>>;

// A resource as the router found it (or an error to report).
struct Resource {
  int status = 200;  // 200, or an error status with a short text body
  std::string content_type = "application/octet-stream";
  std::shared_ptr<const BodySource> body;
  std::string etag;                           // a strong entity tag without quotes; empty: none
  std::optional<std::int64_t> last_modified;  // Unix seconds
  bool may_gzip = false;                      // in-memory and worth compressing when accepted
  HeaderList extra_headers;                   // e.g. Allow on 405, Cache-Control
};

Resource error_resource(int status, const std::string& message);

// The request headers that matter here ("" when absent).
struct RequestHeaders {
  std::string method;  // GET or HEAD (others never reach the planner)
  std::string range, if_range, if_none_match, if_modified_since, accept_encoding;
};

struct Segment {
  std::string literal;                       // sent as is when `source` is null
  std::shared_ptr<const BodySource> source;  // else [offset, offset + length) of it
  std::uint64_t offset = 0, length = 0;
  std::uint64_t size() const { return source ? length : literal.size(); }
};

struct ResponsePlan {
  int status = 200;
  HeaderList headers;  // Content-Length is not among them: it is content_length
  std::vector<Segment> segments;
  std::uint64_t content_length = 0;  // the sum of the segments (HEAD: what GET would send)
  std::uint64_t body_bytes() const { return content_length; }
};

struct PlanOptions {
  int gzip_level = 1;  // 0: never gzip
  std::string multipart_boundary = "brick-serve-byteranges";
};

ResponsePlan plan_response(const RequestHeaders& request, Resource resource, const PlanOptions& options);

// Helpers exposed for tests.
bool accepts_gzip(const std::string& accept_encoding);
// If-None-Match: true when `etag` (unquoted) matches a member (weak comparison) or the list is "*".
bool etag_list_matches(const std::string& if_none_match, const std::string& etag);

}  // namespace brickserve
