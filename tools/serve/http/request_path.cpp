#include "request_path.hpp"

namespace brickserve {

namespace {

constexpr std::size_t kMaxSegments = 32;

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

SplitPath fail(int status, std::string message) {
  SplitPath p;
  p.error = PathError{status, std::move(message)};
  return p;
}

}  // namespace

SplitPath split_request_path(std::string_view target) {
  if (target.empty() || target.front() != '/') {
    return fail(400, "the request target must be an absolute path starting with '/'");
  }
  SplitPath out;
  std::string_view rest = target.substr(1);
  while (!rest.empty()) {
    const std::size_t slash = rest.find('/');
    const std::string_view raw = rest.substr(0, slash);
    if (raw.empty()) return fail(400, "empty path segment ('//')");
    std::string seg;
    seg.reserve(raw.size());
    for (std::size_t i = 0; i < raw.size(); ++i) {
      char c = raw[i];
      if (c == '%') {
        if (raw.size() - i < 3) return fail(400, "truncated percent-escape");
        const int h = hex_value(raw[i + 1]), l = hex_value(raw[i + 2]);
        if (h < 0 || l < 0) return fail(400, "malformed percent-escape");
        c = static_cast<char>(h * 16 + l);
        i += 2;
        if (c == '/' || c == '\\') return fail(400, "encoded path separator");
        if (c == '\0') return fail(400, "encoded NUL byte");
      } else if (c == '\\') {
        return fail(400, "backslash in path");
      }
      const auto u = static_cast<unsigned char>(c);
      if (u == 0) return fail(400, "NUL byte in path");
      if (u < 0x20 || u == 0x7f) return fail(400, "control character in path");
      seg.push_back(c);
    }
    if (seg == "." || seg == "..") return fail(400, "'.' or '..' path segment");
    if (out.segments.size() == kMaxSegments) return fail(400, "too many path segments");
    out.segments.push_back(std::move(seg));
    if (slash == std::string_view::npos) break;
    rest.remove_prefix(slash + 1);
    if (rest.empty()) out.trailing_slash = true;
  }
  return out;
}

}  // namespace brickserve
