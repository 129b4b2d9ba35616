// A static web root (`brick-serve --web DIR`), served under /web/: the hook
// for the browser viewer's page. A file is opened by its path under DIR and
// then checked by what was really opened (its /proc/self/fd link must lie
// inside DIR's real path), so neither ".." (already refused by the path
// parser) nor a symlink out of the root can reach outside; only regular files
// are served, and "/web/", "/web/sub/" serve index.html.
#pragma once

#include <string>
#include <vector>

#include "brickfmt/status.hpp"
#include "http/response_plan.hpp"

namespace brickserve {

class WebRoot {
 public:
  // Errors: kIo (DIR missing), kInvalidArgument (not a directory).
  static brickfmt::Result<WebRoot> open(const std::string& dir);
  // `segments`: the decoded path below /web/; `directory`: the path ended in '/'.
  Resource get(const std::vector<std::string>& segments, bool directory) const;
  const std::string& root() const { return root_; }
  // True when the root holds the browser viewer (viewer/index.html): brick-serve then
  // prints, per file, the URL that opens it there.
  bool has_viewer() const { return has_viewer_; }

 private:
  std::string root_;  // real path, no trailing '/'
  bool has_viewer_ = false;
};

// The directory `brick-serve --web` serves when given none: the installed web
// files (<prefix>/share/brickfmt/web, found beside the executable), else the
// source tree's web/ (a build tree). Holds viewer/ and reader/. Errors: kIo.
brickfmt::Result<std::string> default_web_dir(const std::string& executable);

// The Content-Type for a file name's extension (text/html for .html, ...).
std::string content_type_for(const std::string& name);

}  // namespace brickserve
