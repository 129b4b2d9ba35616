// Generated volumes for tests and benchmarks: "synth:NAME:XxYxZ[:TYPE]", e.g.
// synth:mandelbulb:512x512x512:u16, synth:ramp:7x5x3:i64. Nothing touches the
// disk; read_slab computes the slab's rows (in parallel for large slabs), so
// any size works in O(slab) memory. The TYPE defaults to --type, else u16.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>
#include <vector>

#include "described_input.hpp"
#include "importer_common.hpp"
#include "importers.hpp"
#include "synthetic_fields.hpp"

namespace brickconv {
namespace {

using brickfmt::Status;
using namespace detail;

constexpr std::string_view kPrefix = "synth:";

class SyntheticInput final : public DescribedInput {
 public:
  SyntheticInput(brickfmt::VolumeDesc desc, SyntheticKind kind, std::uint32_t threads)
      : DescribedInput("synthetic", std::move(desc)), kind_(kind), threads_(threads) {}

  Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override {
    BRICKFMT_RETURN_IF_ERROR(check_slab_request(desc(), z0, nz, out.size()));
    const std::uint64_t rows = desc().dims[1] * nz;
    const std::size_t row_bytes = static_cast<std::size_t>(desc().dims[0] * desc().voxel_bytes());
    // Rows are independent, so threads take them from a shared counter; small
    // slabs (and the cheap generators' small volumes) stay on the caller's thread.
    const bool cheap = kind_ == SyntheticKind::kRamp || kind_ == SyntheticKind::kNoise;
    const std::uint64_t work = rows * desc().dims[0] * (cheap ? 1 : 16);
    unsigned n = threads_ ? threads_ : std::max(1u, std::thread::hardware_concurrency());
    n = static_cast<unsigned>(std::min<std::uint64_t>({n, rows, work / (1 << 16) + 1}));
    std::atomic<std::uint64_t> next{0};
    auto worker = [&] {
      for (std::uint64_t r; (r = next.fetch_add(1, std::memory_order_relaxed)) < rows;) {
        fill_synthetic_row(kind_, desc().type, desc().dims, r % desc().dims[1], z0 + r / desc().dims[1],
                           out.subspan(static_cast<std::size_t>(r) * row_bytes, row_bytes));
      }
    };
    std::vector<std::jthread> pool;
    for (unsigned t = 1; t < n; ++t) pool.emplace_back(worker);
    worker();
    return Status::ok();  // the jthreads join as the pool goes out of scope
  }

 private:
  SyntheticKind kind_;
  std::uint32_t threads_;
};

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> parts;
  for (std::size_t b = 0;;) {
    const std::size_t e = s.find(sep, b);
    parts.push_back(s.substr(b, e == std::string_view::npos ? std::string_view::npos : e - b));
    if (e == std::string_view::npos) return parts;
    b = e + 1;
  }
}

}  // namespace

bool probe_synthetic(const InputFiles&, const std::string& path, std::span<const std::byte>) {
  return std::string_view(path).starts_with(kPrefix);
}

OpenResult open_synthetic(const FilesPtr& files, const std::string& path, const ImportOptions& options) {
  const std::string usage = "synthetic volume '" + path +
                            "': expected synth:NAME:XxYxZ[:TYPE] with NAME one of ramp, noise, sphere, "
                            "mandelbulb, ct (e.g. synth:sphere:100x80x60:f32)";
  if (!probe_synthetic(*files, path, {})) return brickfmt::invalid_argument(usage);
  const auto parts = split(std::string_view(path).substr(kPrefix.size()), ':');
  if (parts.size() < 2 || parts.size() > 3) return brickfmt::invalid_argument(usage);
  const auto kind = parse_synthetic_kind(parts[0]);
  if (!kind) return brickfmt::invalid_argument(usage + "; unknown NAME '" + std::string(parts[0]) + "'");
  const auto extents = split(parts[1], 'x');
  brickfmt::VolumeDesc desc;
  if (extents.size() != 3) return brickfmt::invalid_argument(usage);
  for (int i = 0; i < 3; ++i) {
    auto v = parse_uint(extents[i]);
    if (!v) return brickfmt::invalid_argument(usage + "; bad extent '" + std::string(extents[i]) + "'");
    desc.dims[i] = *v;
  }
  if (parts.size() == 3) {
    auto t = brickfmt::parse_voxel_type(parts[2]);
    if (!t) return brickfmt::invalid_argument(usage + "; unknown TYPE '" + std::string(parts[2]) + "'");
    desc.type = *t;
  } else {
    desc.type = options.type.value_or(brickfmt::VoxelType::kU16);
  }
  if (Status s = check_volume_size(path, desc.dims, desc.voxel_bytes()); !s)
    return brickfmt::invalid_argument(s.message());
  // Unit spacing (unless --spacing says otherwise) keeps the generated shapes
  // round on anisotropic grids' index space, which is what tests compare.
  auto& md = desc.metadata;
  brickfmt::set_metadata(md, "source_format", "synthetic");
  brickfmt::set_metadata(md, "source_file", path);
  brickfmt::set_metadata(md, "synthetic.generator", synthetic_kind_name(*kind));
  if (*kind == SyntheticKind::kCt) {
    const bool offset = !brickfmt::voxel_type_is_signed(desc.type);
    const bool coarse = brickfmt::voxel_type_size(desc.type) == 1;
    if (offset || coarse) {  // stored values -> HU, as a DICOM rescale would say
      brickfmt::set_metadata(md, "rescale_slope", coarse ? "16" : "1");
      brickfmt::set_metadata(md, "rescale_intercept", offset ? "-1024" : "0");
    }
    brickfmt::set_metadata(md, "units", "HU");
  }
  BRICKFMT_RETURN_IF_ERROR(apply_header_options(path, options, desc));
  return std::unique_ptr<VolumeInput>(new SyntheticInput(std::move(desc), *kind, options.threads));
}

}  // namespace brickconv
