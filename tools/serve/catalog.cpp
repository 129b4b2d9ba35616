#include "catalog.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace brickserve {

namespace fs = std::filesystem;
using namespace brickfmt;

bool is_servable_name(const std::string& name) {
  if (name.empty() || name.size() > 200 || !std::isalnum(static_cast<unsigned char>(name[0]))) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
  });
}

namespace {

std::string hex(std::uint64_t v) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%llx", static_cast<unsigned long long>(v));
  return buf;
}

Result<std::unique_ptr<Dataset>> open_dataset(const std::string& path, const std::string& name) {
  auto d = std::make_unique<Dataset>();
  d->name = name;
  d->path = path;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) return io_error(path + ": cannot open: " + std::strerror(errno));
  d->fd = std::make_shared<FileDescriptor>(fd);
  struct stat st {};
  if (::fstat(fd, &st) != 0) return io_error(path + ": cannot stat: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) return invalid_argument(path + ": not a regular file");
  d->size = static_cast<std::uint64_t>(st.st_size);
  d->mtime = st.st_mtim.tv_sec;
  const std::uint64_t mtime_ns =
      static_cast<std::uint64_t>(st.st_mtim.tv_sec) * 1000000000ull + static_cast<std::uint64_t>(st.st_mtim.tv_nsec);
  d->etag_base = hex(d->size) + "-" + hex(mtime_ns) + "-" + hex(st.st_ino);
  BRICKFMT_ASSIGN_OR_RETURN(Reader r, Reader::open(path));
  if (r.file_bytes() != d->size) return io_error(path + ": the file changed while it was being opened");
  d->reader = std::make_unique<Reader>(std::move(r));
  return d;
}

}  // namespace

Result<Catalog> Catalog::open(const std::vector<std::string>& paths, std::uint64_t cache_bytes,
                              const std::vector<std::string>& reserved_names, std::vector<std::string>* warnings) {
  std::vector<std::pair<std::string, std::string>> found;  // path, name
  auto consider = [&](const fs::path& file) {
    std::string name = file.filename().string();
    name = name.substr(0, name.size() - 6);
    if (!is_servable_name(name)) {
      warnings->push_back(file.string() + ": skipped: its name is not URL-safe ([A-Za-z0-9][A-Za-z0-9._-]*)");
    } else if (std::find(reserved_names.begin(), reserved_names.end(), name) != reserved_names.end()) {
      warnings->push_back(file.string() + ": skipped: '" + name + "' is a reserved path of brick-serve");
    } else {
      found.emplace_back(file.string(), name);
    }
  };
  for (const std::string& p : paths) {
    std::error_code ec;
    const fs::file_status st = fs::status(p, ec);
    if (ec) return io_error(p + ": " + ec.message());
    if (fs::is_directory(st)) {
      const fs::path root = fs::canonical(p, ec);
      if (ec) return io_error(p + ": " + ec.message());
      std::vector<fs::path> entries;
      for (const auto& e : fs::directory_iterator(root, ec)) entries.push_back(e.path());
      if (ec) return io_error(p + ": cannot list: " + ec.message());
      std::sort(entries.begin(), entries.end());
      for (const fs::path& e : entries) {
        if (e.extension() != ".brick") continue;
        const fs::path real = fs::canonical(e, ec);
        if (ec) {
          warnings->push_back(e.string() + ": skipped: " + ec.message());
          continue;
        }
        if (real.parent_path() != root) {
          warnings->push_back(e.string() + ": skipped: it leads outside " + root.string() + " (to " + real.string() +
                              ")");
          continue;
        }
        if (!fs::is_regular_file(real, ec)) continue;
        consider(e);
      }
    } else if (fs::is_regular_file(st)) {
      if (fs::path(p).extension() != ".brick") return invalid_argument(p + ": not a .brick file");
      consider(fs::path(p));
    } else {
      return invalid_argument(p + ": neither a .brick file nor a directory");
    }
  }
  if (found.empty())
    return invalid_argument("no .brick files to serve in " + std::to_string(paths.size()) + " path(s)");
  Catalog c;
  const std::uint64_t share = cache_bytes / found.size();
  for (const auto& [path, name] : found) {
    if (c.by_name_.count(name)) return invalid_argument("two files are both named '" + name + "': " + path);
    BRICKFMT_ASSIGN_OR_RETURN(auto d, open_dataset(path, name));
    d->cache = std::make_unique<BrickCache>(*d->reader, share, CachePolicy::kLru);
    d->precomputed = std::make_unique<PrecomputedView>(*d->reader);
    d->zarr = std::make_unique<ZarrView>(*d->reader, name);
    c.by_name_[name] = d.get();
    c.datasets_.push_back(std::move(d));
  }
  return c;
}

const Dataset* Catalog::find(const std::string& name) const {
  const auto it = by_name_.find(name);
  return it == by_name_.end() ? nullptr : it->second;
}

}  // namespace brickserve
