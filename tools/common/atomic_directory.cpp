#include "atomic_directory.hpp"

#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <random>

namespace brickcli {

namespace fs = std::filesystem;

brickfmt::Result<AtomicDirectory> AtomicDirectory::create(const std::string& target, bool replace) {
  std::error_code ec;
  if (fs::exists(fs::symlink_status(target, ec)) && !replace) {
    return brickfmt::invalid_argument(target + ": exists (use --force to replace it)");
  }
  const fs::path p = fs::absolute(target, ec);
  const fs::path parent = p.parent_path();
  if (!fs::is_directory(parent, ec)) return brickfmt::io_error(target + ": no directory " + parent.string());
  std::random_device rd;
  char suffix[16];
  std::snprintf(suffix, sizeof suffix, "%08x", static_cast<unsigned>(rd()));
  AtomicDirectory d;
  d.target_ = p.string();
  d.replace_ = replace;
  d.temp_ = (parent / ("." + p.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" + suffix)).string();
  if (!fs::create_directory(d.temp_, ec)) {
    const std::string msg = target + ": cannot create " + d.temp_ + ": " + ec.message();
    d.temp_.clear();
    return brickfmt::io_error(msg);
  }
  return d;
}

AtomicDirectory::AtomicDirectory(AtomicDirectory&& o) noexcept
    : target_(std::move(o.target_)), temp_(std::move(o.temp_)), replace_(o.replace_) {
  o.temp_.clear();
}

AtomicDirectory::~AtomicDirectory() {
  if (!temp_.empty()) {
    std::error_code ec;
    fs::remove_all(temp_, ec);
  }
}

brickfmt::Status AtomicDirectory::write_file(const std::string& relative, std::string_view bytes) {
  const fs::path p = fs::path(temp_) / relative;
  std::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  if (ec) return brickfmt::io_error(p.parent_path().string() + ": cannot create: " + ec.message());
  std::FILE* f = std::fopen(p.c_str(), "wb");
  if (!f) return brickfmt::io_error(p.string() + ": cannot create: " + std::strerror(errno));
  const bool wrote = bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const int err = errno;
  if (std::fclose(f) != 0 || !wrote) {
    return brickfmt::io_error(p.string() + ": write failed: " + std::strerror(wrote ? errno : err));
  }
  return brickfmt::Status::ok();
}

brickfmt::Status AtomicDirectory::commit() {
  std::error_code ec;
  const bool exists = fs::exists(fs::symlink_status(target_, ec));
  if (!exists) {
    if (::renameat2(AT_FDCWD, temp_.c_str(), AT_FDCWD, target_.c_str(), RENAME_NOREPLACE) != 0) {
      return brickfmt::io_error(target_ + ": rename failed: " + std::strerror(errno));
    }
    temp_.clear();
    return brickfmt::Status::ok();
  }
  if (!replace_) return brickfmt::invalid_argument(target_ + ": appeared while writing; left untouched");
  // Swap the new tree in at once; the old one, now under the temporary name, is removed.
  if (::renameat2(AT_FDCWD, temp_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
    return brickfmt::io_error(target_ + ": rename failed: " + std::strerror(errno));
  }
  fs::remove_all(temp_, ec);
  temp_.clear();
  if (ec) return brickfmt::io_error(target_ + ": replaced, but the old tree could not be removed: " + ec.message());
  return brickfmt::Status::ok();
}

}  // namespace brickcli
