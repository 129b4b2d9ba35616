#include "brickfmt/verify.hpp"

#include "cli_common.hpp"
#include "inspect_actions.hpp"

namespace brickinspect {

using namespace brickfmt;

VerifyResult verify_file(const Reader& r, unsigned threads, bool quiet) {
  brickcli::ProgressLine progress(!quiet);
  VerifyProgressCallback show;
  if (progress.enabled()) {
    show = [&](std::uint64_t done, std::uint64_t total, std::uint64_t bytes) {
      progress.update(double(done) / double(total), bytes, "verifying");
    };
  }
  VerifyReport v = verify_bricks(r, threads, show);
  progress.finish();
  return VerifyResult{v.bricks, v.checked_bytes, std::move(v.problems), v.unreadable};
}

}  // namespace brickinspect
