// fuzz_seeds OUT_DIR [GOLDEN_DIR]: the seed corpora, one folder per seed kind
// (the SEEDS word of each line in fuzz/CMakeLists.txt):
//   files/      small .brick files the library writes — every voxel type, codec, shuffle
//               mode, layout, downsampling filter, ghost width, component count, lossy
//               method, sub-brick tables, constant and NaN bricks — and every .brick
//               under GOLDEN_DIR (tests/golden: the valid and the invalid ones)
//   index/      the superblock and index of each of those files (no payloads)
//   lz4/ lz4hc/ zstd/ bzip2/ zfp/ quantized/   each stored brick of that kind, behind
//               the 8-byte brick header of fuzz_support.hpp
//   shuffle/    byte strings with element sizes 1..16
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "brickfmt/builder.hpp"
#include "brickfmt/reader.hpp"
#include "codec/checksum.hpp"
#include "codec/payload.hpp"
#include "format/index_codec.hpp"
#include "fuzz_support.hpp"

namespace {
using namespace brickfmt;
namespace fs = std::filesystem;

// A volume from a formula (no files): small values keep the histograms, and so the seeds, small.
class FormulaSource final : public SlabSource {
 public:
  FormulaSource(VolumeDesc d, int kind) : desc_(std::move(d)), kind_(kind) {}
  const VolumeDesc& describe() const override { return desc_; }
  Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override {
    const std::size_t s = voxel_type_size(desc_.type);
    const std::uint64_t plane = desc_.dims[0] * desc_.dims[1] * desc_.components;
    for (std::uint64_t i = 0; i < plane * nz; ++i) {
      const std::uint64_t g = z0 * plane + i;
      const double v = kind_ == 0 ? 1 : kind_ == 1 ? double(g % 23) : 1.0 + double((g * 7919) % 101) / 128.0;
      write_scalar(v, g, out.data() + i * s);
    }
    return Status::ok();
  }

 private:
  void write_scalar(double v, std::uint64_t g, std::byte* p) const {
    switch (desc_.type) {
      case VoxelType::kU8:
        return put<std::uint8_t>(static_cast<std::uint8_t>(v), p);
      case VoxelType::kI8:
        return put<std::int8_t>(static_cast<std::int8_t>(v - 11), p);
      case VoxelType::kU16:
        return put<std::uint16_t>(static_cast<std::uint16_t>(v), p);
      case VoxelType::kI16:
        return put<std::int16_t>(static_cast<std::int16_t>(v - 11), p);
      case VoxelType::kU32:
        return put<std::uint32_t>(static_cast<std::uint32_t>(v), p);
      case VoxelType::kI32:
        return put<std::int32_t>(static_cast<std::int32_t>(v), p);
      case VoxelType::kU64:
        return put<std::uint64_t>(static_cast<std::uint64_t>(v), p);
      case VoxelType::kI64:
        return put<std::int64_t>(static_cast<std::int64_t>(v), p);
      case VoxelType::kF32:
        return put<float>(kind_ == 3 && g % 17 == 0 ? NAN : static_cast<float>(v), p);
      case VoxelType::kF64:
        return put<double>(kind_ == 3 && g % 17 == 0 ? NAN : v, p);
    }
  }
  template <class T>
  static void put(T v, std::byte* p) {
    std::memcpy(p, &v, sizeof(T));
  }
  VolumeDesc desc_;
  int kind_;  // 0 constant, 1 integers 0..22, 2 fractions in [1, 1.8], 3 fractions with NaNs
};

struct Recipe {
  VoxelType type = VoxelType::kU16;
  std::uint32_t components = 1;
  Vec3u dims{9, 7, 5};
  int kind = 1;
  BuildOptions opt;
};

std::vector<Recipe> recipes() {
  std::vector<Recipe> all;
  auto base = [] {
    Recipe r;
    r.opt.brick_inner = {4, 4, 2};
    r.opt.threads = 1;
    return r;
  };
  for (int t = 0; t < kVoxelTypeCount; ++t) {
    Recipe r = base();
    r.type = static_cast<VoxelType>(t);
    r.kind = voxel_type_is_float(r.type) ? 2 : 1;
    all.push_back(r);
  }
  for (const char* codec : {"none", "lz4", "lz4hc:9", "zstd:3", "zstd:-3", "bzip2:9"}) {
    for (ShuffleMode sh : {ShuffleMode::kAuto, ShuffleMode::kOn, ShuffleMode::kOff}) {
      Recipe r = base();
      r.opt.chain = make_codec_chain(*parse_codec_spec(codec), sh);
      all.push_back(r);
    }
  }
  for (std::uint32_t c = 2; c <= 4; ++c) {
    Recipe r = base();
    r.type = VoxelType::kF32;
    r.components = c;
    r.kind = 2;
    all.push_back(r);
  }
  for (std::uint32_t g : {0u, 2u, 4u}) {
    Recipe r = base();
    r.opt.ghost = g;
    all.push_back(r);
  }
  for (Layout l : {Layout::kScanline, Layout::kMorton, Layout::kRandom}) {
    Recipe r = base();
    r.opt.layout = l;
    r.opt.layout_seed = 42;
    r.dims = {17, 9, 4};
    all.push_back(r);
  }
  for (int f = 1; f <= 5; ++f) {
    Recipe r = base();
    r.opt.downsample = static_cast<DownsampleFilter>(f);
    all.push_back(r);
  }
  {
    Recipe r = base();  // constant bricks only
    r.kind = 0;
    all.push_back(r);
  }
  for (Vec3u d : {Vec3u{1, 1, 1}, Vec3u{6, 5, 1}, Vec3u{1, 1, 7}}) {
    Recipe r = base();
    r.dims = d;
    all.push_back(r);
  }
  {
    Recipe r = base();  // sub-brick tables (format 1.1)
    r.dims = {16, 12, 8};
    r.opt.brick_inner = {8, 8, 8};
    r.opt.sub_brick_stats = {{{4, 4, 4}, 1}, {{2, 2, 2}, 2}};
    all.push_back(r);
  }
  for (VoxelType t : {VoxelType::kF32, VoxelType::kF64}) {
    for (int kind : {2, 3}) {  // lossy (format 1.2); kind 3's NaN bricks stay exact
      Recipe z = base();
      z.type = t;
      z.kind = kind;
      z.opt.chain = make_codec_chain(*parse_codec_spec("zfp:accuracy=1e-2"), z.opt.chain.shuffle());
      all.push_back(z);
      for (std::uint32_t bits : {8u, 16u}) {
        Recipe q = base();
        q.type = t;
        q.kind = kind;
        q.opt.chain = make_codec_chain(*parse_codec_spec(bits == 8 ? "zstd:1" : "lz4"), ShuffleMode::kOn, bits);
        all.push_back(q);
      }
    }
  }
  return all;
}

std::vector<std::byte> read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::vector<char> c((std::istreambuf_iterator<char>(f)), {});
  std::vector<std::byte> b(c.size());
  if (!c.empty()) std::memcpy(b.data(), c.data(), c.size());
  return b;
}

void write_bytes(const fs::path& p, std::span<const std::byte> b) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// Adds a seed to a kind's folder under a name that is its content's checksum (no duplicates).
class Corpus {
 public:
  explicit Corpus(fs::path root) : root_(std::move(root)) {}
  void add(const std::string& kind, std::span<const std::byte> bytes) {
    fs::create_directories(root_ / kind);
    char name[32];
    std::snprintf(name, sizeof(name), "%016llx", (unsigned long long)detail::checksum64(bytes));
    if (seen_[kind].insert(name).second) write_bytes(root_ / kind / name, bytes);
  }
  std::size_t count(const std::string& kind) { return seen_[kind].size(); }

 private:
  fs::path root_;
  std::map<std::string, std::set<std::string>> seen_;
};

// The seed kind of a stored brick: "quantized", or its codec's name (none: no codec target).
const char* brick_kind(const BrickRecord& rec) {
  if (detail::quantize_bits_of(rec.filters) != 0) return "quantized";
  return rec.codec == CodecId::kNone ? nullptr : codec_name(rec.codec);
}

// A file's index and each of its stored bricks, as seeds of the other kinds.
void add_parts(Corpus& corpus, const std::vector<std::byte>& file) {
  if (file.size() >= 64) {
    std::uint64_t index_bytes = 0;
    std::memcpy(&index_bytes, file.data() + 24, 8);
    if (index_bytes <= file.size() - 64) corpus.add("index", std::span(file).first(64 + index_bytes));
  }
  auto r = Reader::open(make_memory_file(file));
  if (!r) return;
  for (std::size_t k = 0; k < r->level_count(); ++k) {
    const Vec3u g = r->level(k).brick_grid;
    for (std::uint64_t i = 0; i < product(g); ++i) {
      const Vec3u pos{i % g[0], (i / g[0]) % g[1], i / g[0] / g[1]};
      const BrickRecord& rec = r->brick(k, pos);
      const char* kind = brick_kind(rec);
      if (rec.is_constant() || kind == nullptr || corpus.count(kind) >= 300) continue;
      const detail::BrickShape shape{r->description().volume.type, r->description().volume.components,
                                     r->brick_dims(k, pos, true)};
      std::vector<std::byte> seed =
          brickfmt_fuzz::brick_input_header(shape, rec.filters, static_cast<std::uint8_t>(rec.codec));
      seed.insert(seed.end(), file.begin() + static_cast<std::ptrdiff_t>(rec.offset),
                  file.begin() + static_cast<std::ptrdiff_t>(rec.offset + rec.stored_bytes));
      corpus.add(kind, seed);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: fuzz_seeds OUT_DIR [GOLDEN_DIR]\n");
    return 2;
  }
  const fs::path out = argv[1];
  fs::create_directories(out);
  Corpus corpus(out);
  const fs::path scratch = out / "scratch.brick";
  for (const Recipe& r : recipes()) {
    VolumeDesc d;
    d.dims = r.dims;
    d.type = r.type;
    d.components = r.components;
    d.spacing = {1.0, 1.25, 2.0};
    set_metadata(d.metadata, "source_format", "seed");
    FormulaSource src(d, r.kind);
    auto report = build_file(src, r.opt, scratch.string());
    if (!report) {
      std::fprintf(stderr, "fuzz_seeds: %s\n", report.status().message().c_str());
      return 1;
    }
    const std::vector<std::byte> file = read_bytes(scratch);
    corpus.add("files", file);
    add_parts(corpus, file);
  }
  fs::remove(scratch);
  if (argc > 2 && fs::is_directory(argv[2])) {
    for (const auto& e : fs::recursive_directory_iterator(argv[2])) {
      if (e.is_regular_file() && e.path().extension() == ".brick") {
        const std::vector<std::byte> file = read_bytes(e.path());
        corpus.add("files", file);
        add_parts(corpus, file);
      }
    }
  }
  std::mt19937 rng(7);
  for (std::size_t elem = 1; elem <= 16; ++elem) {
    for (std::size_t len : {0u, 1u, 15u, 64u, 257u}) {
      std::vector<std::byte> b(1 + len);
      b[0] = std::byte(static_cast<std::uint8_t>(elem));
      for (std::size_t i = 1; i < b.size(); ++i) b[i] = std::byte(static_cast<std::uint8_t>(rng()));
      corpus.add("shuffle", b);
    }
  }
  for (const char* kind : {"files", "index", "lz4", "lz4hc", "zstd", "bzip2", "zfp", "quantized", "shuffle"}) {
    std::printf("%s %zu\n", kind, corpus.count(kind));
  }
  return 0;
}
