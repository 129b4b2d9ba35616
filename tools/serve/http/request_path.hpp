// The request target of an HTTP request, turned into safe path segments.
// brick-serve never opens a file named by a request without this: every
// segment is percent-decoded exactly once and then rejected if it could
// step outside the served root or smuggle a separator past the split.
//
//   auto segs = brickserve::split_request_path("/ct/precomputed/0/0-64_0-64_0-64");
//   // {"ct", "precomputed", "0", "0-64_0-64_0-64"}
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace brickserve {

struct PathError {
  int status = 400;     // 400 for a malformed target, 404 for one that names nothing servable
  std::string message;  // for the log and the response body
};

struct SplitPath {
  std::vector<std::string> segments;  // decoded; never "", ".", ".."; no '/', '\\' or NUL inside
  bool trailing_slash = false;        // "/web/" names a directory index
  std::optional<PathError> error;
};

// `target`: the path of the request target as received (origin-form, without
// the query). Rejected, each with its reason: not starting with '/' (absolute-
// form and authority-form targets are not served), a malformed or encoded-
// separator escape (%2F, %5C), an encoded or literal NUL, control bytes, a
// backslash, empty segments ("//"), "." and ".." segments (literal or
// encoded), and more than 32 segments. "/" gives no segments.
SplitPath split_request_path(std::string_view target);

}  // namespace brickserve
