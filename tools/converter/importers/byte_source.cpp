// The file and memory implementations of the byte-source seam (byte_source.hpp).
#include "byte_source.hpp"

#include <fcntl.h>
#include <fnmatch.h>
#include <glob.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <utility>

namespace brickconv {

using brickfmt::Result;
using brickfmt::Status;
namespace fs = std::filesystem;

Status ByteSource::read_exact(std::uint64_t offset, std::span<std::byte> out) const {
  std::size_t done = 0;
  while (done < out.size()) {
    BRICKFMT_ASSIGN_OR_RETURN(std::size_t n, read_some(offset + done, out.subspan(done)));
    if (n == 0)
      return brickfmt::corrupt("'" + name() + "' ends at byte " + std::to_string(offset + done) +
                               "; data continue to byte " + std::to_string(offset + out.size()));
    done += n;
  }
  return Status::ok();
}

namespace {

// A read-only descriptor; its close cannot lose data, so its result is not checked.
class FileSource final : public ByteSource {
 public:
  FileSource(int fd, std::string path, std::uint64_t size) : fd_(fd), path_(std::move(path)), size_(size) {}
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;
  ~FileSource() override { ::close(fd_); }

  const std::string& name() const override { return path_; }
  std::uint64_t size() const override { return size_; }
  const std::string* disk_path() const override { return &path_; }
  Result<std::size_t> read_some(std::uint64_t offset, std::span<std::byte> out) const override {
    for (;;) {
      const ssize_t n = ::pread(fd_, out.data(), out.size(), static_cast<off_t>(offset));
      if (n >= 0) return static_cast<std::size_t>(n);
      if (errno != EINTR)
        return brickfmt::io_error("reading '" + path_ + "' at byte " + std::to_string(offset) + ": " +
                                  std::strerror(errno));
    }
  }

 private:
  int fd_;
  std::string path_;
  std::uint64_t size_;
};

class MemorySource final : public ByteSource {
 public:
  MemorySource(std::shared_ptr<const std::vector<std::byte>> bytes, std::string name)
      : bytes_(std::move(bytes)), name_(std::move(name)) {}
  const std::string& name() const override { return name_; }
  std::uint64_t size() const override { return bytes_->size(); }
  std::optional<std::span<const std::byte>> in_memory() const override { return std::span(*bytes_); }
  Result<std::size_t> read_some(std::uint64_t offset, std::span<std::byte> out) const override {
    if (offset >= bytes_->size()) return std::size_t{0};
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(out.size(), bytes_->size() - offset));
    if (n) std::memcpy(out.data(), bytes_->data() + offset, n);
    return n;
  }

 private:
  std::shared_ptr<const std::vector<std::byte>> bytes_;
  std::string name_;
};

// --- the filesystem ---------------------------------------------------------------

class DiskFiles final : public InputFiles {
 public:
  Result<std::unique_ptr<ByteSource>> open(const std::string& name) const override { return open_file_source(name); }

  EntryKind kind(const std::string& name) const override {
    std::error_code ec;
    const fs::file_status st = fs::status(name, ec);
    if (!fs::exists(st)) return EntryKind::kMissing;
    if (fs::is_regular_file(st)) return EntryKind::kFile;
    if (fs::is_directory(st)) return EntryKind::kDirectory;
    return EntryKind::kOther;
  }

  Result<std::vector<std::string>> list(const std::string& dir, bool recursive, std::size_t max_files) const override {
    return recursive ? walk<fs::recursive_directory_iterator>(dir, max_files)
                     : walk<fs::directory_iterator>(dir, max_files);
  }

  std::vector<std::string> glob(const std::string& pattern, std::size_t max_files) const override {
    std::vector<std::string> out;
    glob_t g{};
    if (::glob(pattern.c_str(), 0, nullptr, &g) == 0) {
      for (std::size_t i = 0; i < g.gl_pathc && out.size() <= max_files; ++i) {
        std::error_code ec;
        if (fs::is_regular_file(g.gl_pathv[i], ec)) out.emplace_back(g.gl_pathv[i]);
      }
    }
    globfree(&g);
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  template <class Iterator>
  static Result<std::vector<std::string>> walk(const std::string& dir, std::size_t max_files) {
    std::vector<std::string> found;
    std::error_code ec;
    Iterator it(dir, fs::directory_options::skip_permission_denied, ec), end;
    for (; !ec && it != end && found.size() <= max_files; it.increment(ec)) {
      std::error_code fec;
      if (it->is_regular_file(fec)) found.push_back(it->path().string());
    }
    if (ec) return brickfmt::io_error("cannot list directory '" + dir + "': " + ec.message());
    std::sort(found.begin(), found.end());
    return found;
  }
};

// "./a//b/" -> "a/b"; "" and "." -> "".
std::string normalise(const std::string& name) {
  std::string n = fs::path(name).lexically_normal().generic_string();
  while (n.size() > 1 && n.back() == '/') n.pop_back();
  return n == "." ? std::string() : n;
}

}  // namespace

Result<std::unique_ptr<ByteSource>> open_file_source(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return brickfmt::io_error("cannot open '" + path + "': " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || S_ISDIR(st.st_mode)) {
    const std::string why = S_ISDIR(st.st_mode) ? "it is a directory" : std::strerror(errno);
    ::close(fd);
    return brickfmt::io_error("cannot read '" + path + "': " + why);
  }
  return std::unique_ptr<ByteSource>(new FileSource(fd, path, static_cast<std::uint64_t>(st.st_size)));
}

std::unique_ptr<ByteSource> make_memory_source(std::shared_ptr<const std::vector<std::byte>> bytes, std::string name) {
  return std::make_unique<MemorySource>(std::move(bytes), std::move(name));
}

Result<std::string> read_head(const ByteSource& source, std::size_t max_bytes) {
  std::string text(static_cast<std::size_t>(std::min<std::uint64_t>(source.size(), max_bytes)), '\0');
  std::size_t done = 0;
  while (done < text.size()) {
    auto bytes = std::as_writable_bytes(std::span<char>(text)).subspan(done);
    BRICKFMT_ASSIGN_OR_RETURN(std::size_t n, source.read_some(done, bytes));
    if (n == 0) break;  // the file shrank since it was opened
    done += n;
  }
  text.resize(done);
  return text;
}

Result<std::span<const std::byte>> whole_contents(const ByteSource& source, std::vector<std::byte>& holder,
                                                  std::uint64_t max_bytes) {
  if (auto m = source.in_memory()) return *m;
  if (source.size() > max_bytes)
    return brickfmt::unsupported("'" + source.name() + "' (" + std::to_string(source.size()) +
                                 " bytes) is too large to read into memory (limit " + std::to_string(max_bytes) + ")");
  holder.resize(static_cast<std::size_t>(source.size()));
  BRICKFMT_RETURN_IF_ERROR(source.read_exact(0, holder));
  return std::span<const std::byte>(holder);
}

FilesPtr disk_files() {
  static const auto files = std::make_shared<const DiskFiles>();
  return files;
}

// --- named in-memory files -----------------------------------------------------------

void MemoryFiles::add(const std::string& name, std::vector<std::byte> bytes) {
  files_[normalise(name)] = std::make_shared<const std::vector<std::byte>>(std::move(bytes));
}

Result<std::unique_ptr<ByteSource>> MemoryFiles::open(const std::string& name) const {
  const std::string n = normalise(name);
  const auto it = files_.find(n);
  if (it == files_.end()) {
    if (kind(name) == EntryKind::kDirectory) return brickfmt::io_error("cannot read '" + name + "': it is a directory");
    return brickfmt::io_error("cannot open '" + name + "': No such file or directory");
  }
  return make_memory_source(it->second, name);
}

EntryKind MemoryFiles::kind(const std::string& name) const {
  const std::string n = normalise(name);
  if (files_.count(n)) return EntryKind::kFile;
  const std::string prefix = n.empty() ? std::string() : n + "/";
  const auto it = files_.lower_bound(prefix);
  return it != files_.end() && it->first.starts_with(prefix) ? EntryKind::kDirectory : EntryKind::kMissing;
}

Result<std::vector<std::string>> MemoryFiles::list(const std::string& dir, bool recursive,
                                                   std::size_t max_files) const {
  if (kind(dir) != EntryKind::kDirectory) return brickfmt::io_error("cannot list directory '" + dir + "': not found");
  const std::string n = normalise(dir);
  const std::string prefix = n.empty() ? std::string() : n + "/";
  std::vector<std::string> out;
  for (auto it = files_.lower_bound(prefix); it != files_.end() && it->first.starts_with(prefix); ++it) {
    if (!recursive && it->first.find('/', prefix.size()) != std::string::npos) continue;
    if (out.size() > max_files) break;
    out.push_back(it->first);
  }
  return out;
}

std::vector<std::string> MemoryFiles::glob(const std::string& pattern, std::size_t max_files) const {
  const std::string p = normalise(pattern);
  std::vector<std::string> out;
  for (const auto& [name, bytes] : files_) {
    if (out.size() > max_files) break;
    if (::fnmatch(p.c_str(), name.c_str(), FNM_PATHNAME) == 0) out.push_back(name);
  }
  return out;
}

}  // namespace brickconv
