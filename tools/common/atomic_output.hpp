// Tool-side output files (extracted raw voxels, reports): written to a hidden
// temporary beside the target and renamed into place only when complete.
#pragma once

#include <cstdio>
#include <span>
#include <string>
#include <string_view>

#include "brickfmt/status.hpp"

namespace brickcli {

class AtomicOutput {
 public:
  static brickfmt::Result<AtomicOutput> create(const std::string& target);
  AtomicOutput(AtomicOutput&& o) noexcept : target_(std::move(o.target_)), temp_(std::move(o.temp_)), f_(o.f_) {
    o.f_ = nullptr;
    o.temp_.clear();
  }
  AtomicOutput& operator=(AtomicOutput&&) = delete;
  ~AtomicOutput();
  brickfmt::Status write(std::span<const std::byte> bytes);
  brickfmt::Status commit();  // checked close + rename

 private:
  AtomicOutput() = default;
  std::string target_, temp_;
  std::FILE* f_ = nullptr;
};

// The whole of `text` into `path`, atomically (temporary, checked close, rename).
brickfmt::Status write_file_atomically(const std::string& path, std::string_view text);

}  // namespace brickcli
