// No exception leaves the library: when an allocation fails inside a call that
// returns Status or Result, the call returns kOutOfMemory (status.hpp), and a
// failed conversion leaves no output. This binary replaces the global operator
// new so that allocations of at least `g_fail_from` bytes throw std::bad_alloc,
// as they do when memory runs out; the library (a shared object) uses it too.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <new>

#include "brickfmt/brick_cache.hpp"
#include "brickfmt/brick_source.hpp"
#include "brickfmt/builder.hpp"
#include "brickfmt/ray_guidance.hpp"
#include "brickfmt/rebrick.hpp"
#include "memory_source.hpp"

namespace {
std::atomic<std::size_t> g_fail_from{SIZE_MAX};  // allocations of this size or more fail

void* allocate(std::size_t n, std::size_t align) {
  if (n >= g_fail_from.load(std::memory_order_relaxed)) throw std::bad_alloc();
  void* p = align > alignof(std::max_align_t) ? std::aligned_alloc(align, (n + align - 1) / align * align)
                                              : std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}

// Fails allocations of `bytes` or more while it lives.
class FailAllocations {
 public:
  explicit FailAllocations(std::size_t bytes) { g_fail_from = bytes; }
  ~FailAllocations() { g_fail_from = SIZE_MAX; }
};
}  // namespace

void* operator new(std::size_t n) { return allocate(n, 0); }
void* operator new[](std::size_t n) { return allocate(n, 0); }
void* operator new(std::size_t n, std::align_val_t a) { return allocate(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return allocate(n, static_cast<std::size_t>(a)); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return allocate(n, 0);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return allocate(n, 0);
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace brickfmt {
namespace {

using testing::MemorySource;
using testing::TempDir;

class AllocationFailure : public ::testing::Test {
 protected:
  void SetUp() override {
    VolumeDesc d;
    d.dims = {64, 48, 40};
    d.type = VoxelType::kF32;
    std::vector<float> v(product(d.dims));
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>((i * 31) % 1000) / 7.0f;
    desc_ = d;
    data_ = testing::to_bytes(v);
    MemorySource src(d, data_);
    BuildOptions o;
    o.brick_inner = {32, 32, 32};
    o.chain = make_codec_chain(*parse_codec_spec("zstd:1"), ShuffleMode::kOn);
    path_ = tmp_.file("f.brick");
    ASSERT_TRUE(build_file(src, o, path_).is_ok());
    auto r = Reader::open(path_);
    ASSERT_TRUE(r.is_ok());
    reader_ = std::make_unique<Reader>(std::move(*r));
  }
  static void expect_oom(const Status& s, const char* what) {
    EXPECT_EQ(s.code(), ErrorCode::kOutOfMemory) << what << ": " << s.message();
    EXPECT_NE(s.message().find("out of memory"), std::string::npos) << s.message();
  }
  TempDir tmp_;
  std::string path_;
  VolumeDesc desc_;
  std::vector<std::byte> data_;
  std::unique_ptr<Reader> reader_;
};

TEST_F(AllocationFailure, ReaderOpenReturnsOutOfMemory) {
  FailAllocations f(4096);  // the index alone is larger
  auto r = Reader::open(path_);
  ASSERT_FALSE(r.is_ok());
  expect_oom(r.status(), "Reader::open");
}

TEST_F(AllocationFailure, ReadBrickWithoutGhostsReturnsOutOfMemory) {
  std::vector<std::byte> out(reader_->brick_bytes(0, {0, 0, 0}, false));
  FailAllocations f(64 << 10);  // the decode scratch (the brick with its ghosts) cannot be had
  expect_oom(reader_->read_brick(0, {0, 0, 0}, out, false), "read_brick");
}

TEST_F(AllocationFailure, ReadBoxReturnsOutOfMemory) {
  std::vector<std::byte> out(8 * 8 * 8 * 4);
  FailAllocations f(64 << 10);
  expect_oom(reader_->read_box(0, Box{{0, 0, 0}, {8, 8, 8}}, out), "read_box");
}

TEST_F(AllocationFailure, CacheGetReturnsOutOfMemoryAndStaysUsable) {
  BrickCache cache(*reader_, 64 << 20, CachePolicy::kLru);
  {
    FailAllocations f(64 << 10);
    auto b = cache.get(0, {1, 0, 0});
    ASSERT_FALSE(b.is_ok());
    expect_oom(b.status(), "BrickCache::get");
  }
  // Another brick still decodes: the failed slot did not wedge the cache.
  auto b = cache.get(0, {0, 1, 0});
  ASSERT_TRUE(b.is_ok()) << b.status().message();
}

TEST_F(AllocationFailure, RebrickedViewAndPoolReturnOutOfMemory) {
  BrickCache cache(*reader_, 64 << 20, CachePolicy::kLru);
  auto view = RebrickedView::create(cache, {16, 16, 16}, 1);
  ASSERT_TRUE(view.is_ok());
  std::vector<std::byte> out(view->brick_bytes(0, {0, 0, 0}, true));
  auto source = make_stored_source(*reader_);
  BrickPool pool(*source, 0, 64 << 20, CachePolicy::kLru);
  FailAllocations f(64 << 10);
  expect_oom(view->read_brick(0, {0, 0, 0}, out, true), "RebrickedView::read_brick");
  auto paged = pool.page_in(std::vector<std::uint64_t>{pack_brick_key(0, 0)});
  ASSERT_FALSE(paged.is_ok());
  expect_oom(paged.status(), "BrickPool::page_in");
}

TEST_F(AllocationFailure, BuildFileReturnsOutOfMemoryAndLeavesNoFile) {
  MemorySource src(desc_, data_);
  BuildOptions o;
  o.brick_inner = {16, 16, 16};
  const std::string out = tmp_.file("never.brick");
  {
    FailAllocations f(1 << 20);  // the brick staging chunks (4 MiB) cannot be had
    auto r = build_file(src, o, out);
    ASSERT_FALSE(r.is_ok());
    expect_oom(r.status(), "build_file");
  }
  EXPECT_FALSE(std::filesystem::exists(out));
  for (const auto& e : std::filesystem::directory_iterator(tmp_.path()))
    EXPECT_EQ(e.path().filename().string().find(".never.brick"), std::string::npos) << e.path();
}

}  // namespace
}  // namespace brickfmt
