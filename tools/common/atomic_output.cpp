#include "atomic_output.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace brickcli {

brickfmt::Result<AtomicOutput> AtomicOutput::create(const std::string& target) {
  AtomicOutput out;
  out.target_ = target;
  const std::filesystem::path p(target);
  out.temp_ = (p.parent_path() / ("." + p.filename().string() + ".tmp-" + std::to_string(::getpid()))).string();
  out.f_ = std::fopen(out.temp_.c_str(), "wb");
  if (!out.f_) {
    const std::string msg = target + ": cannot create: " + std::strerror(errno);
    out.temp_.clear();
    return brickfmt::io_error(msg);
  }
  return out;
}

AtomicOutput::~AtomicOutput() {
  if (f_) std::fclose(f_);
  if (!temp_.empty()) std::remove(temp_.c_str());
}

brickfmt::Status AtomicOutput::write(std::span<const std::byte> bytes) {
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f_) != bytes.size()) {
    return brickfmt::io_error(target_ + ": write failed: " + std::strerror(errno));
  }
  return brickfmt::Status::ok();
}

brickfmt::Status AtomicOutput::commit() {
  std::FILE* f = f_;
  f_ = nullptr;
  if (std::fclose(f) != 0) return brickfmt::io_error(target_ + ": close failed: " + std::strerror(errno));
  if (std::rename(temp_.c_str(), target_.c_str()) != 0) {
    return brickfmt::io_error(target_ + ": rename failed: " + std::strerror(errno));
  }
  temp_.clear();
  return brickfmt::Status::ok();
}

brickfmt::Status write_file_atomically(const std::string& path, std::string_view text) {
  BRICKFMT_ASSIGN_OR_RETURN(AtomicOutput out, AtomicOutput::create(path));
  BRICKFMT_RETURN_IF_ERROR(out.write(std::as_bytes(std::span(text.data(), text.size()))));
  return out.commit();
}

}  // namespace brickcli
