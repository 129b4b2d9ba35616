// verify_bricks: every brick decoded, a broken one reported by name and offset
// (and only that one), the same on one thread and many, progress on the caller.
#include <gtest/gtest.h>

#include <fstream>
#include <thread>

#include "brickfmt/builder.hpp"
#include "brickfmt/verify.hpp"
#include "memory_source.hpp"

namespace brickfmt {
namespace {

TEST(Verify, EveryBrickAndOnlyTheBrokenOne) {
  testing::TempDir tmp;
  VolumeDesc desc;
  desc.dims = {30, 20, 17};
  desc.type = VoxelType::kI32;
  std::vector<std::int32_t> values(product(desc.dims));
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<std::int32_t>((i * 2654435761u) % 100000);
  testing::MemorySource src(desc, testing::to_bytes(values));
  BuildOptions opt;
  opt.brick_inner = {8, 8, 8};
  ASSERT_TRUE(build_file(src, opt, tmp.file("v.brick")));
  std::ifstream in(tmp.file("v.brick"), std::ios::binary);
  std::string s((std::istreambuf_iterator<char>(in)), {});
  std::vector<std::byte> bytes(s.size());
  std::memcpy(bytes.data(), s.data(), s.size());

  auto good = Reader::open(make_memory_file(bytes));
  ASSERT_TRUE(good);
  std::uint64_t total = 0, stored = 0;
  for (std::size_t k = 0; k < good->level_count(); ++k) {
    total += good->bricks(k).size();
    for (const BrickRecord& r : good->bricks(k)) stored += r.stored_bytes;
  }
  const VerifyReport ok = verify_bricks(*good, 1);
  EXPECT_EQ(ok.bricks, total);
  EXPECT_EQ(ok.checked_bytes, stored);
  EXPECT_TRUE(ok.problems.empty());

  const BrickRecord& rec = good->brick(0, {2, 1, 1});
  bytes[rec.offset + 3] ^= std::byte{1};
  auto bad = Reader::open(make_memory_file(bytes));
  ASSERT_TRUE(bad);
  std::uint64_t calls = 0;
  const std::thread::id caller = std::this_thread::get_id();
  for (unsigned threads : {1u, 3u}) {
    const VerifyReport v = verify_bricks(*bad, threads, [&](std::uint64_t done, std::uint64_t all, std::uint64_t) {
      EXPECT_EQ(std::this_thread::get_id(), caller);
      EXPECT_LE(done, all);
      ++calls;
    });
    ASSERT_EQ(v.problems.size(), 1u);
    EXPECT_FALSE(v.unreadable);  // corrupt, not an I/O failure
    EXPECT_NE(v.problems[0].find("level 0 brick (2,1,1)"), std::string::npos) << v.problems[0];
    EXPECT_NE(v.problems[0].find("offset " + std::to_string(rec.offset)), std::string::npos) << v.problems[0];
    EXPECT_EQ(v.bricks, total);
  }
  EXPECT_GE(calls, 2u);  // at least once per run
}

}  // namespace
}  // namespace brickfmt
