// Builds a tiny file through the installed API and reads it back.
#include <brickfmt/builder.hpp>
#include <brickfmt/ray_guidance.hpp>
#include <brickfmt/reader.hpp>

#include <cstdio>
#include <cstring>
#include <vector>

namespace {
class Ramp final : public brickfmt::SlabSource {
 public:
  Ramp() {
    desc_.dims = {20, 10, 5};
    desc_.type = brickfmt::VoxelType::kU16;
  }
  const brickfmt::VolumeDesc& describe() const override { return desc_; }
  brickfmt::Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override {
    auto* v = reinterpret_cast<std::uint16_t*>(out.data());
    for (std::uint64_t i = 0; i < 200 * nz; ++i) v[i] = static_cast<std::uint16_t>(z0 * 200 + i);
    return brickfmt::Status::ok();
  }

 private:
  brickfmt::VolumeDesc desc_;
};
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  Ramp ramp;
  brickfmt::BuildOptions opt;
  opt.brick_inner = {8, 8, 8};
  auto report = brickfmt::build_file(ramp, opt, argv[1]);
  if (!report) {
    std::fprintf(stderr, "%s\n", report.status().message().c_str());
    return 1;
  }
  auto reader = brickfmt::Reader::open(argv[1]);
  if (!reader) return 1;
  std::vector<std::byte> all(1000 * 2);
  if (!reader->read_box(0, brickfmt::Box{{0, 0, 0}, {20, 10, 5}}, all).is_ok()) return 1;
  std::uint16_t v = 0;
  std::memcpy(&v, all.data() + 2 * 999, 2);
  // The ray-guidance API a renderer builds on: pool, missing-brick set, level choice.
  auto source = brickfmt::make_stored_source(*reader);
  brickfmt::BrickPool pool(*source, 0, 1 << 20, brickfmt::CachePolicy::kFrameAware);
  brickfmt::MissingBrickSet missing(64);
  if (!pool.pin_coarsest().is_ok() || pool.lookup(0, 0) != nullptr || !missing.insert(brickfmt::pack_brick_key(0, 0)))
    return 1;
  auto paged = pool.page_in(missing.drain());
  if (!paged.is_ok() || paged->paged != 1 || pool.lookup(0, 0)[0] != 0.f) return 1;
  std::printf("levels %zu, last voxel %u\n", reader->level_count(), v);
  return v == 999 ? 0 : 1;
}
