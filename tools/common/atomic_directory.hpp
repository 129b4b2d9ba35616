// Tool-side output directories (brick-export's trees): built in a hidden
// temporary directory beside the target and renamed into place only when
// complete, so the target name never holds a partial tree. An existing
// target is refused, or with `replace` swapped out atomically
// (renameat2 RENAME_EXCHANGE) and then removed.
#pragma once

#include <string>
#include <string_view>

#include "brickfmt/status.hpp"

namespace brickcli {

class AtomicDirectory {
 public:
  // Errors: kIo (cannot create), kInvalidArgument (the target exists and !replace).
  static brickfmt::Result<AtomicDirectory> create(const std::string& target, bool replace);
  AtomicDirectory(AtomicDirectory&& o) noexcept;
  AtomicDirectory& operator=(AtomicDirectory&&) = delete;
  ~AtomicDirectory();  // removes the temporary tree unless committed

  // The temporary directory to write into.
  const std::string& path() const { return temp_; }
  // Writes `bytes` to path()/relative (creating parent directories), checking close.
  brickfmt::Status write_file(const std::string& relative, std::string_view bytes);
  brickfmt::Status commit();

 private:
  AtomicDirectory() = default;
  std::string target_, temp_;
  bool replace_ = false;
};

}  // namespace brickcli
