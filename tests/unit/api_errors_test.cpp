// Errors are values at the API (status.hpp): a Result never holds an OK status
// without a value, value() of an error stops with a message instead of undefined
// behaviour, accessors given an index outside the file stop with a message
// instead of throwing std::out_of_range through the API. (Allocation failures:
// tests/oom/allocation_failure_test.cpp.)
#include <gtest/gtest.h>

#include "brickfmt/brick_source.hpp"
#include "brickfmt/builder.hpp"
#include "brickfmt/ray_guidance.hpp"
#include "brickfmt/rebrick.hpp"
#include "memory_source.hpp"

namespace brickfmt {
namespace {

TEST(ApiErrors, AResultFromAnOkStatusIsAnInternalError) {
  Result<int> r = Status::ok();
  EXPECT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kInternal);
  EXPECT_NE(r.status().message().find("OK status without a value"), std::string::npos);
  Result<int> v = 7;
  EXPECT_TRUE(v.is_ok());
  EXPECT_TRUE(v.status().is_ok());
  EXPECT_EQ(*v, 7);
}

TEST(ApiErrorsDeathTest, ValueOfAnErrorStopsWithItsMessage) {
  Result<int> r = corrupt("ct.brick: index checksum mismatch");
  EXPECT_DEATH((void)r.value(), "value\\(\\) of a Result that holds an error: ct.brick: index checksum mismatch");
  EXPECT_DEATH((void)*r, "holds an error");
  Result<std::string> s = io_error("gone");
  EXPECT_DEATH((void)s->size(), "holds an error: gone");
  EXPECT_DEATH((void)std::move(s).value(), "holds an error: gone");
}

class AccessorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    VolumeDesc d;
    d.dims = {20, 12, 9};
    std::vector<std::uint8_t> v(product(d.dims));
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint8_t>(i * 7);
    testing::MemorySource src(d, testing::to_bytes(v));
    BuildOptions o;
    o.brick_inner = {8, 8, 8};
    ASSERT_TRUE(build_file(src, o, tmp_.file("a.brick")).is_ok());
    auto r = Reader::open(tmp_.file("a.brick"));
    ASSERT_TRUE(r.is_ok());
    reader_ = std::make_unique<Reader>(std::move(*r));
  }
  testing::TempDir tmp_;
  std::unique_ptr<Reader> reader_;
};

TEST_F(AccessorTest, ReaderAccessorsOutsideTheFileStopWithAMessage) {
  const std::size_t n = reader_->level_count();
  EXPECT_DEATH((void)reader_->level(n), "Reader::level: level index outside the file");
  EXPECT_DEATH((void)reader_->bricks(n + 5), "Reader::bricks: level index outside the file");
  EXPECT_DEATH((void)reader_->brick(0, {3, 0, 0}), "Reader::brick: brick position outside the level's grid");
  EXPECT_DEATH((void)reader_->histogram(0, 1), "Reader::histogram: level or component outside the file");
  // The Status-returning calls report the same mistakes as errors.
  std::vector<std::byte> b(16);
  EXPECT_EQ(reader_->read_brick(n, {0, 0, 0}, b, true).code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(reader_->read_brick(0, {3, 0, 0}, b, true).code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(reader_->read_box(n, Box{{0, 0, 0}, {1, 1, 1}}, b).code(), ErrorCode::kInvalidArgument);
  auto none = Reader::open(std::unique_ptr<RandomAccessFile>());
  ASSERT_FALSE(none.is_ok());
  EXPECT_EQ(none.status().code(), ErrorCode::kInvalidArgument);
}

TEST_F(AccessorTest, ViewSelectorAndSourceAccessorsStopWithAMessage) {
  BrickCache cache(*reader_, 1 << 20, CachePolicy::kLru);
  auto view = RebrickedView::create(cache, {4, 4, 4}, 1);
  ASSERT_TRUE(view.is_ok());
  EXPECT_DEATH((void)view->level(99), "RebrickedView::level: level index outside the file");
  EXPECT_DEATH((void)view->record(0, {5, 0, 0}), "RebrickedView::record: small brick position outside");
  std::vector<LevelGeometry> levels;
  for (std::size_t k = 0; k < reader_->level_count(); ++k) levels.push_back(reader_->level(k));
  LevelSelector lod(levels);
  EXPECT_DEATH((void)lod.threshold(levels.size()), "LevelSelector::threshold: level index outside the file");
  auto source = make_stored_source(*reader_);
  EXPECT_DEATH((void)source->range(0, {0, 0, 0}, 1), "BrickSource::range: component outside the volume");
  std::vector<float> f(product(source->brick_dims(0, {0, 0, 0})));
  EXPECT_EQ(source->read_brick(0, {0, 0, 0}, 1, f).code(), ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace brickfmt
