// The .brick files brick-serve serves, found once at start-up: each file
// named on the command line, and every *.brick directly inside each
// directory named (not recursively). A directory entry whose real path lies
// outside that directory (a symlink out of the root) is skipped with a
// warning; so is a name that is not URL-safe or is reserved. Requests look
// files up by name here — no request path ever reaches the file system.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "brickfmt/brick_cache.hpp"
#include "http/body_source.hpp"
#include "views/precomputed_view.hpp"
#include "views/zarr_view.hpp"

namespace brickserve {

struct Dataset {
  std::string name;  // the URL name: the file name without ".brick"
  std::string path;  // as found
  std::shared_ptr<const FileDescriptor> fd;
  std::uint64_t size = 0;
  std::int64_t mtime = 0;  // seconds
  std::string etag_base;   // size, mtime (ns) and inode, in hex
  std::unique_ptr<brickfmt::Reader> reader;
  std::unique_ptr<brickfmt::BrickCache> cache;
  std::unique_ptr<PrecomputedView> precomputed;
  std::unique_ptr<ZarrView> zarr;
};

class Catalog {
 public:
  // Opens every file (validating it: a damaged file stops start-up with its
  // error). `cache_bytes` is shared out equally between the files' caches.
  // Errors: kInvalidArgument (nothing to serve, duplicate names), kIo,
  // kCorrupt, kUnsupported.
  static brickfmt::Result<Catalog> open(const std::vector<std::string>& paths, std::uint64_t cache_bytes,
                                        const std::vector<std::string>& reserved_names,
                                        std::vector<std::string>* warnings);
  const Dataset* find(const std::string& name) const;
  const std::vector<std::unique_ptr<Dataset>>& datasets() const { return datasets_; }

 private:
  std::vector<std::unique_ptr<Dataset>> datasets_;
  std::map<std::string, const Dataset*> by_name_;
};

// Names brick-serve accepts: [A-Za-z0-9][A-Za-z0-9._-]*, at most 200 bytes.
bool is_servable_name(const std::string& name);

}  // namespace brickserve
