// The importers' byte-source seam (tools/converter/byte_source.hpp): files and
// memory read alike (short reads only at the end, exact reads naming the byte),
// and named in-memory files behave as a small filesystem (normalised names,
// directories implied by '/', listing, glob patterns).
#include "byte_source.hpp"

#include <gtest/gtest.h>

#include "fixtures_util.hpp"

namespace {

using brickfmt::ErrorCode;
using namespace brickfmt_test;

std::vector<std::byte> bytes_of(std::string_view s) {
  const auto b = std::as_bytes(std::span(s.data(), s.size()));
  return {b.begin(), b.end()};
}

// Both implementations: the same bytes, the same errors.
TEST(ByteSource, FileAndMemoryReadAlike) {
  TempDir dir;
  const auto content = bytes_of("0123456789abcdef");
  write_file(dir.file("f.bin"), content);
  auto file = brickconv::open_file_source(dir.file("f.bin"));
  ASSERT_TRUE(file.is_ok()) << file.status().message();
  auto memory =
      brickconv::make_memory_source(std::make_shared<const std::vector<std::byte>>(content), "in-memory f.bin");
  for (const brickconv::ByteSource* s : {file->get(), memory.get()}) {
    SCOPED_TRACE(s->name());
    EXPECT_EQ(s->size(), 16u);
    std::vector<std::byte> four(4);
    ASSERT_TRUE(s->read_exact(10, four).is_ok());
    EXPECT_EQ(as_text(four), "abcd");
    auto some = s->read_some(14, four);  // two bytes are left
    ASSERT_TRUE(some.is_ok());
    EXPECT_EQ(*some, 2u);
    EXPECT_EQ(*s->read_some(16, four), 0u);
    EXPECT_EQ(*s->read_some(1000, four), 0u);
    const brickfmt::Status past = s->read_exact(14, four);
    ASSERT_FALSE(past.is_ok());
    EXPECT_EQ(past.code(), ErrorCode::kCorrupt);
    EXPECT_EQ(past.message(), "'" + s->name() + "' ends at byte 16; data continue to byte 18");
    auto head = brickconv::read_head(*s, 5);
    ASSERT_TRUE(head.is_ok());
    EXPECT_EQ(*head, "01234");
    std::vector<std::byte> holder;
    auto whole = brickconv::whole_contents(*s, holder, 16);
    ASSERT_TRUE(whole.is_ok());
    EXPECT_TRUE(std::equal(whole->begin(), whole->end(), content.begin(), content.end()));
    EXPECT_EQ(brickconv::whole_contents(*s, holder, 15).status().code(),
              s->in_memory() ? ErrorCode::kOk : ErrorCode::kUnsupported);  // in place: no copy, no limit
  }
  EXPECT_NE((*file)->disk_path(), nullptr);
  EXPECT_FALSE((*file)->in_memory().has_value());
  EXPECT_EQ(memory->disk_path(), nullptr);
  ASSERT_TRUE(memory->in_memory().has_value());
  EXPECT_EQ(memory->in_memory()->size(), 16u);
}

TEST(ByteSource, OpeningWhatIsNotAFileIsAnIoError) {
  TempDir dir;
  for (const std::string& p : {dir.file("missing"), dir.path().string()}) {
    auto s = brickconv::open_file_source(p);
    ASSERT_FALSE(s.is_ok()) << p;
    EXPECT_EQ(s.status().code(), ErrorCode::kIo);
    EXPECT_NE(s.status().message().find(p), std::string::npos) << s.status().message();
  }
  brickconv::MemoryFiles files;
  files.add("d/a.dcm", bytes_of("a"));
  EXPECT_EQ(files.open("d").status().code(), ErrorCode::kIo);
  EXPECT_NE(files.open("d").status().message().find("is a directory"), std::string::npos);
  EXPECT_NE(files.open("nope").status().message().find("cannot open 'nope'"), std::string::npos);
}

TEST(MemoryFiles, NamesDirectoriesListingAndPatterns) {
  brickconv::MemoryFiles files;
  files.add("./series//a.dcm", bytes_of("a"));
  files.add("series/b.dcm", bytes_of("bb"));
  files.add("series/sub/c.dcm", bytes_of("ccc"));
  files.add("slices/s10.png", bytes_of("x"));
  files.add("slices/s2.png", bytes_of("y"));
  files.add("top.nrrd", bytes_of("NRRD0004"));
  using brickconv::EntryKind;
  EXPECT_EQ(files.kind("series/a.dcm"), EntryKind::kFile);
  EXPECT_EQ(files.kind("series"), EntryKind::kDirectory);
  EXPECT_EQ(files.kind("series/"), EntryKind::kDirectory);
  EXPECT_EQ(files.kind("."), EntryKind::kDirectory);
  EXPECT_EQ(files.kind("serie"), EntryKind::kMissing);  // a prefix of a name is no directory
  EXPECT_EQ(files.kind("series/sub/c"), EntryKind::kMissing);
  auto a = files.open("series/./a.dcm");
  ASSERT_TRUE(a.is_ok());
  EXPECT_EQ((*a)->size(), 1u);
  EXPECT_EQ((*a)->name(), "series/./a.dcm");  // as asked for, for messages
  auto flat = files.list("series", false, 100);
  ASSERT_TRUE(flat.is_ok());
  EXPECT_EQ(*flat, (std::vector<std::string>{"series/a.dcm", "series/b.dcm"}));
  auto deep = files.list("series/", true, 100);
  ASSERT_TRUE(deep.is_ok());
  EXPECT_EQ(*deep, (std::vector<std::string>{"series/a.dcm", "series/b.dcm", "series/sub/c.dcm"}));
  auto capped = files.list("series", true, 1);  // at most max + 1: the caller sees there are more
  ASSERT_TRUE(capped.is_ok());
  EXPECT_EQ(capped->size(), 2u);
  EXPECT_FALSE(files.list("nowhere", true, 10).is_ok());
  EXPECT_EQ(files.glob("slices/s*.png", 100), (std::vector<std::string>{"slices/s10.png", "slices/s2.png"}));
  EXPECT_EQ(files.glob("*.dcm", 100), std::vector<std::string>{});  // '*' does not cross '/'
  EXPECT_EQ(files.glob("series/*/c.dcm", 100), std::vector<std::string>{"series/sub/c.dcm"});
  // Replacing a file replaces its bytes; sources opened before keep theirs.
  auto before = files.open("top.nrrd");
  files.add("top.nrrd", bytes_of("NRRD0005 longer"));
  EXPECT_EQ((*before)->size(), 8u);
  EXPECT_EQ((*files.open("top.nrrd"))->size(), 15u);
}

TEST(DiskFiles, KindsListingAndPatterns) {
  TempDir dir;
  std::filesystem::create_directories(dir.path() / "sub");
  write_text(dir.file("a.png"), "a");
  write_text(dir.file("b.png"), "b");
  write_text(dir.file("sub/c.png"), "c");
  const auto files = brickconv::disk_files();
  EXPECT_EQ(files->kind(dir.file("a.png")), brickconv::EntryKind::kFile);
  EXPECT_EQ(files->kind(dir.file("sub")), brickconv::EntryKind::kDirectory);
  EXPECT_EQ(files->kind(dir.file("zzz")), brickconv::EntryKind::kMissing);
  auto flat = files->list(dir.path().string(), false, 100);
  ASSERT_TRUE(flat.is_ok());
  EXPECT_EQ(*flat, (std::vector<std::string>{dir.file("a.png"), dir.file("b.png")}));
  auto deep = files->list(dir.path().string(), true, 100);
  ASSERT_TRUE(deep.is_ok());
  EXPECT_EQ(deep->size(), 3u);
  EXPECT_EQ(files->glob(dir.file("*.png"), 100), (std::vector<std::string>{dir.file("a.png"), dir.file("b.png")}));
  EXPECT_EQ(files->list(dir.file("zzz"), true, 100).status().code(), ErrorCode::kIo);
}

}  // namespace
