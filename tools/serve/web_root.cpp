#include "web_root.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstring>
#include <filesystem>

namespace brickserve {

brickfmt::Result<WebRoot> WebRoot::open(const std::string& dir) {
  std::error_code ec;
  const auto real = std::filesystem::canonical(dir, ec);
  if (ec) return brickfmt::io_error("--web " + dir + ": " + ec.message());
  if (!std::filesystem::is_directory(real)) return brickfmt::invalid_argument("--web " + dir + ": not a directory");
  WebRoot w;
  w.root_ = real.string();
  w.has_viewer_ = std::filesystem::is_regular_file(real / "viewer" / "index.html", ec);
  return w;
}

brickfmt::Result<std::string> default_web_dir(const std::string& executable) {
  std::error_code ec;
  std::filesystem::path exe = std::filesystem::canonical("/proc/self/exe", ec);
  if (ec) exe = std::filesystem::absolute(executable, ec);
  std::vector<std::filesystem::path> candidates{exe.parent_path().parent_path() / "share" / "brickfmt" / "web"};
#ifdef BRICKFMT_SOURCE_WEB_DIR
  candidates.emplace_back(BRICKFMT_SOURCE_WEB_DIR);
#endif
  std::string tried;
  for (const auto& c : candidates) {
    if (std::filesystem::is_regular_file(c / "viewer" / "index.html", ec)) return c.string();
    tried += (tried.empty() ? "" : ", ") + c.string();
  }
  return brickfmt::io_error("--web: the viewer's files are in none of " + tried + " (give --web=DIR)");
}

std::string content_type_for(const std::string& name) {
  static const std::pair<const char*, const char*> kTypes[] = {
      {".html", "text/html; charset=utf-8"},
      {".htm", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".wasm", "application/wasm"},
      {".png", "image/png"},
      {".jpg", "image/jpeg"},
      {".jpeg", "image/jpeg"},
      {".svg", "image/svg+xml"},
      {".txt", "text/plain; charset=utf-8"},
      {".md", "text/markdown; charset=utf-8"},
      {".map", "application/json"},
      {".brick", "application/octet-stream"},
      {".ico", "image/x-icon"},
  };
  const std::size_t dot = name.rfind('.');
  if (dot != std::string::npos) {
    const std::string ext = name.substr(dot);
    for (const auto& [e, t] : kTypes) {
      if (ext == e) return t;
    }
  }
  return "application/octet-stream";
}

Resource WebRoot::get(const std::vector<std::string>& segments, bool directory) const {
  std::string rel;
  for (const std::string& s : segments) rel += "/" + s;
  if (directory || segments.empty()) rel += "/index.html";
  const std::string path = root_ + rel;
  // O_NONBLOCK: opening a FIFO must not hang the worker; it is refused below.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) return error_resource(errno == EACCES ? 403 : 404, "not found");
  auto holder = std::make_shared<FileDescriptor>(fd);
  char link[PATH_MAX + 1];
  const std::string self = "/proc/self/fd/" + std::to_string(fd);
  const ssize_t n = ::readlink(self.c_str(), link, PATH_MAX);
  if (n <= 0) return error_resource(500, "cannot check the file's real path");
  const std::string real(link, static_cast<std::size_t>(n));
  if (real.size() <= root_.size() || real.compare(0, root_.size(), root_) != 0 || real[root_.size()] != '/') {
    return error_resource(404, "not found");  // a symlink out of the web root
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) return error_resource(404, "not found");
  Resource r;
  r.content_type = content_type_for(rel);
  r.body = std::make_shared<FileBody>(holder, static_cast<std::uint64_t>(st.st_size));
  char tag[80];
  std::snprintf(tag, sizeof tag, "w%llx-%llx-%llx", static_cast<unsigned long long>(st.st_size),
                static_cast<unsigned long long>(st.st_mtim.tv_sec) * 1000000000ull +
                    static_cast<unsigned long long>(st.st_mtim.tv_nsec),
                static_cast<unsigned long long>(st.st_ino));
  r.etag = tag;
  r.last_modified = st.st_mtim.tv_sec;
  return r;
}

}  // namespace brickserve
