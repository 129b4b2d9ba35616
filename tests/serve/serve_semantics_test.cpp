// The HTTP rules brick-serve follows, checked without sockets: byte ranges
// (RFC 9110 §14), request paths, conditional requests and the response plan,
// and the precomputed chunk-id arithmetic.
#include <gtest/gtest.h>

#include "http/byte_ranges.hpp"
#include "http/http_dates.hpp"
#include "http/request_path.hpp"
#include "http/response_plan.hpp"
#include "views/precomputed_view.hpp"
#include "views/sharding.hpp"

namespace brickserve {
namespace {

TEST(ByteRanges, SingleSuffixOpenAndClamped) {
  auto d = decide_ranges("bytes=0-9", 100);
  ASSERT_EQ(d.kind, RangeDecision::kParts);
  ASSERT_EQ(d.parts.size(), 1u);
  EXPECT_EQ(d.parts[0].first, 0u);
  EXPECT_EQ(d.parts[0].length, 10u);
  d = decide_ranges("bytes=-10", 100);
  EXPECT_EQ(d.parts[0].first, 90u);
  EXPECT_EQ(d.parts[0].length, 10u);
  d = decide_ranges("bytes=-1000", 100);  // a suffix longer than the body: all of it
  EXPECT_EQ(d.parts[0].first, 0u);
  EXPECT_EQ(d.parts[0].length, 100u);
  d = decide_ranges("bytes=95-", 100);
  EXPECT_EQ(d.parts[0].length, 5u);
  d = decide_ranges("bytes=95-5000", 100);  // last-pos past the end is clamped
  EXPECT_EQ(d.parts[0].length, 5u);
  d = decide_ranges("BYTES = 1-1", 100);  // unit case-insensitive, OWS around '='
  ASSERT_EQ(d.kind, RangeDecision::kParts);
  EXPECT_EQ(d.parts[0].length, 1u);
  d = decide_ranges("bytes=99999999999999999999999-", 100);  // saturates: unsatisfiable, never wraps
  EXPECT_EQ(d.kind, RangeDecision::kUnsatisfiable);
}

TEST(ByteRanges, MultipleAreSortedAndCoalesced) {
  auto d = decide_ranges("bytes=50-59, 0-9,10-19 ,, 55-70", 100);
  ASSERT_EQ(d.kind, RangeDecision::kParts);
  ASSERT_EQ(d.parts.size(), 2u);
  EXPECT_EQ(d.parts[0].first, 0u);
  EXPECT_EQ(d.parts[0].length, 20u);  // 0-9 and 10-19 touch
  EXPECT_EQ(d.parts[1].first, 50u);
  EXPECT_EQ(d.parts[1].length, 21u);  // 50-59 and 55-70 overlap
  d = decide_ranges("bytes=0-0,2-2", 3);
  EXPECT_EQ(d.parts.size(), 2u);
}

TEST(ByteRanges, UnsatisfiableAndIgnored) {
  EXPECT_EQ(decide_ranges("bytes=100-", 100).kind, RangeDecision::kUnsatisfiable);
  EXPECT_EQ(decide_ranges("bytes=-0", 100).kind, RangeDecision::kUnsatisfiable);
  EXPECT_EQ(decide_ranges("bytes=0-", 0).kind, RangeDecision::kUnsatisfiable);
  EXPECT_EQ(decide_ranges("bytes=200-300,400-", 100).kind, RangeDecision::kUnsatisfiable);
  // One satisfiable spec is enough.
  EXPECT_EQ(decide_ranges("bytes=200-300,0-0", 100).kind, RangeDecision::kParts);
  // Ignored (the whole representation): no header, other units, bad syntax.
  EXPECT_EQ(decide_ranges("", 100).kind, RangeDecision::kWhole);
  EXPECT_EQ(decide_ranges("items=0-1", 100).kind, RangeDecision::kWhole);
  EXPECT_EQ(decide_ranges("bytes=5-3", 100).kind, RangeDecision::kWhole);
  EXPECT_EQ(decide_ranges("bytes=a-b", 100).kind, RangeDecision::kWhole);
  EXPECT_EQ(decide_ranges("bytes=1", 100).kind, RangeDecision::kWhole);
  EXPECT_EQ(decide_ranges("bytes=", 100).kind, RangeDecision::kWhole);
  EXPECT_EQ(decide_ranges("bytes=+1-2", 100).kind, RangeDecision::kWhole);
  std::string many = "bytes=";
  for (std::size_t i = 0; i <= kMaxRangeSpecs; ++i) many += std::to_string(2 * i) + "-" + std::to_string(2 * i) + ",";
  EXPECT_EQ(decide_ranges(many, 10000).kind, RangeDecision::kUnsatisfiable);  // excessive
}

TEST(RequestPath, SplitsAndDecodesOnce) {
  auto p = split_request_path("/ct/precomputed/0/0-16_0-16_0-16");
  ASSERT_FALSE(p.error);
  ASSERT_EQ(p.segments.size(), 4u);
  EXPECT_EQ(p.segments[3], "0-16_0-16_0-16");
  p = split_request_path("/a%20b/%41");
  ASSERT_FALSE(p.error);
  EXPECT_EQ(p.segments[0], "a b");
  EXPECT_EQ(p.segments[1], "A");
  p = split_request_path("/%2541");  // decoded once: "%41", not "A"
  EXPECT_EQ(p.segments[0], "%41");
  p = split_request_path("/web/");
  EXPECT_TRUE(p.trailing_slash);
  EXPECT_TRUE(split_request_path("/").segments.empty());
}

TEST(RequestPath, RejectsEverythingThatCouldLeaveTheRoot) {
  for (const char* bad : {"/../etc/passwd",
                          "/a/../../b",
                          "/./a",
                          "/%2e%2e/etc",
                          "/%2E%2e/x",
                          "/a%2Fb",
                          "/a%2fb",
                          "/a%5Cb",
                          "/a\\b",
                          "/a%00b",
                          "//etc/passwd",
                          "/a//b",
                          "etc/passwd",
                          "http://x/a.brick",
                          "*",
                          "",
                          "/%",
                          "/%4",
                          "/%zz",
                          "/a\x01",
                          "/a%0a"}) {
    EXPECT_TRUE(split_request_path(bad).error) << bad;
  }
  EXPECT_TRUE(split_request_path(std::string("/a\0b", 4)).error);
  std::string deep;
  for (int i = 0; i < 40; ++i) deep += "/a";
  EXPECT_TRUE(split_request_path(deep).error);
}

TEST(HttpDates, RoundTripAndStrictness) {
  EXPECT_EQ(format_http_date(784111777), "Sun, 06 Nov 1994 08:49:37 GMT");
  EXPECT_EQ(parse_http_date("Sun, 06 Nov 1994 08:49:37 GMT"), 784111777);
  EXPECT_FALSE(parse_http_date("Sunday, 06-Nov-94 08:49:37 GMT"));
  EXPECT_FALSE(parse_http_date("Sun Nov  6 08:49:37 1994"));
  EXPECT_FALSE(parse_http_date("Sun, 06 Foo 1994 08:49:37 GMT"));
}

Resource resource_of(std::string body, bool may_gzip = false) {
  Resource r;
  r.body = std::make_shared<MemoryBody>(std::move(body));
  r.etag = "abc";
  r.last_modified = 784111777;
  r.may_gzip = may_gzip;
  return r;
}

std::string body_of(const ResponsePlan& p) {
  std::string s;
  for (const Segment& seg : p.segments) {
    if (!seg.source) {
      s += seg.literal;
    } else {
      std::string part(seg.length, '\0');
      EXPECT_TRUE(seg.source->read(seg.offset, part));
      s += part;
    }
  }
  return s;
}

std::string header_of(const ResponsePlan& p, const std::string& name) {
  for (const auto& [k, v] : p.headers) {
    if (k == name) return v;
  }
  return "";
}

TEST(ResponsePlan, ConditionalRequests) {
  RequestHeaders get{"GET"};
  auto p = plan_response(get, resource_of("0123456789"), {});
  EXPECT_EQ(p.status, 200);
  EXPECT_EQ(header_of(p, "ETag"), "\"abc\"");
  EXPECT_EQ(header_of(p, "Last-Modified"), "Sun, 06 Nov 1994 08:49:37 GMT");
  EXPECT_EQ(body_of(p), "0123456789");
  get.if_none_match = "\"x\", W/\"abc\"";
  EXPECT_EQ(plan_response(get, resource_of("0123456789"), {}).status, 304);
  get.if_none_match = "\"x\"";
  EXPECT_EQ(plan_response(get, resource_of("0123456789"), {}).status, 200);
  get.if_none_match = "*";
  EXPECT_EQ(plan_response(get, resource_of("0123456789"), {}).status, 304);
  get.if_none_match.clear();
  get.if_modified_since = "Sun, 06 Nov 1994 08:49:37 GMT";
  EXPECT_EQ(plan_response(get, resource_of("0123456789"), {}).status, 304);
  get.if_modified_since = "Sat, 05 Nov 1994 08:49:37 GMT";
  EXPECT_EQ(plan_response(get, resource_of("0123456789"), {}).status, 200);
}

TEST(ResponsePlan, RangesAndIfRange) {
  RequestHeaders get{"GET"};
  get.range = "bytes=2-4";
  auto p = plan_response(get, resource_of("0123456789"), {});
  EXPECT_EQ(p.status, 206);
  EXPECT_EQ(header_of(p, "Content-Range"), "bytes 2-4/10");
  EXPECT_EQ(body_of(p), "234");
  EXPECT_EQ(p.content_length, 3u);
  get.if_range = "\"abc\"";
  EXPECT_EQ(plan_response(get, resource_of("0123456789"), {}).status, 206);
  get.if_range = "\"other\"";  // another representation now: the whole of it
  p = plan_response(get, resource_of("0123456789"), {});
  EXPECT_EQ(p.status, 200);
  EXPECT_EQ(body_of(p), "0123456789");
  get.if_range = "W/\"abc\"";  // If-Range needs a strong match
  EXPECT_EQ(plan_response(get, resource_of("0123456789"), {}).status, 200);
  get.if_range = "Sun, 06 Nov 1994 08:49:37 GMT";
  EXPECT_EQ(plan_response(get, resource_of("0123456789"), {}).status, 206);
  get.if_range.clear();
  get.range = "bytes=20-";
  p = plan_response(get, resource_of("0123456789"), {});
  EXPECT_EQ(p.status, 416);
  EXPECT_EQ(header_of(p, "Content-Range"), "bytes */10");
  RequestHeaders head{"HEAD"};
  head.range = "bytes=2-4";  // HEAD ignores Range
  p = plan_response(head, resource_of("0123456789"), {});
  EXPECT_EQ(p.status, 200);
  EXPECT_EQ(p.content_length, 10u);
}

TEST(ResponsePlan, MultipartByteranges) {
  RequestHeaders get{"GET"};
  get.range = "bytes=0-1,8-9";
  PlanOptions o;
  o.multipart_boundary = "B";
  Resource r = resource_of("0123456789");
  r.content_type = "application/octet-stream";
  const auto p = plan_response(get, r, o);
  EXPECT_EQ(p.status, 206);
  EXPECT_EQ(header_of(p, "Content-Type"), "multipart/byteranges; boundary=B");
  EXPECT_EQ(body_of(p),
            "--B\r\nContent-Type: application/octet-stream\r\nContent-Range: bytes 0-1/10\r\n\r\n01"
            "\r\n--B\r\nContent-Type: application/octet-stream\r\nContent-Range: bytes 8-9/10\r\n\r\n89"
            "\r\n--B--\r\n");
  EXPECT_EQ(p.content_length, body_of(p).size());
}

TEST(ResponsePlan, GzipOnlyWhenAcceptedAndItsOwnTag) {
  EXPECT_TRUE(accepts_gzip("gzip, deflate, br"));
  EXPECT_TRUE(accepts_gzip("deflate;q=1, gzip;q=0.5"));
  EXPECT_FALSE(accepts_gzip("gzip;q=0"));
  EXPECT_FALSE(accepts_gzip("identity"));
  EXPECT_FALSE(accepts_gzip(""));
  RequestHeaders get{"GET"};
  get.accept_encoding = "gzip";
  const std::string big(5000, 'a');
  auto p = plan_response(get, resource_of(big, true), {});
  EXPECT_EQ(header_of(p, "Content-Encoding"), "gzip");
  EXPECT_EQ(header_of(p, "ETag"), "\"abc-gzip\"");
  EXPECT_EQ(header_of(p, "Vary"), "Accept-Encoding");
  EXPECT_LT(p.content_length, big.size());
  get.range = "bytes=0-9";  // a range is of the identity coding
  p = plan_response(get, resource_of(big, true), {});
  EXPECT_EQ(header_of(p, "Content-Encoding"), "");
  EXPECT_EQ(p.status, 206);
}

TEST(PrecomputedNames, CanonicalIntegersOnly) {
  EXPECT_EQ(parse_canonical_uint("0"), 0u);
  EXPECT_EQ(parse_canonical_uint("18446744073709551615"), UINT64_MAX);
  EXPECT_FALSE(parse_canonical_uint("18446744073709551616"));
  EXPECT_FALSE(parse_canonical_uint("01"));
  EXPECT_FALSE(parse_canonical_uint("+1"));
  EXPECT_FALSE(parse_canonical_uint(""));
}

TEST(CompressedMorton, FollowsTheSpecBitByBit) {
  // A cubic power-of-two grid: the ordinary Morton code.
  EXPECT_EQ(compressed_morton_code({1, 0, 0}, {4, 4, 4}), 1u);
  EXPECT_EQ(compressed_morton_code({0, 1, 0}, {4, 4, 4}), 2u);
  EXPECT_EQ(compressed_morton_code({0, 0, 1}, {4, 4, 4}), 4u);
  EXPECT_EQ(compressed_morton_code({3, 3, 3}, {4, 4, 4}), 63u);
  // Dimensions of extent 1 contribute no bits; x alone is the identity.
  EXPECT_EQ(compressed_morton_code({5, 0, 0}, {8, 1, 1}), 5u);
  // grid (4, 2, 1): bit 0 of x, bit 0 of y, then bit 1 of x (y has no bit 1).
  EXPECT_EQ(compressed_morton_code({2, 0, 0}, {4, 2, 1}), 4u);
  EXPECT_EQ(compressed_morton_code({3, 1, 0}, {4, 2, 1}), 7u);
  EXPECT_EQ(compressed_morton_bits({4, 2, 1}), 3);
  EXPECT_EQ(compressed_morton_bits({1, 1, 1}), 0);
  EXPECT_EQ(compressed_morton_bits({5, 3, 2}), 3 + 2 + 1);
}

TEST(Sharding, ShardAndMinishardBits) {
  ShardingSpec s;
  s.preshift_bits = 1;
  s.minishard_bits = 2;
  s.shard_bits = 3;
  // identity: id 0b1'011'01'1 >> 1 = 0b1'011'01: minishard 0b01, shard 0b011.
  const std::uint64_t id = 0b1011011;
  EXPECT_EQ(s.minishard_of(id), 1u);
  EXPECT_EQ(s.shard_of(id), 3u);
  EXPECT_EQ(s.shard_file_name(3), "3.shard");
  s.shard_bits = 9;
  EXPECT_EQ(s.shard_file_name(0x1a), "01a.shard");
  s.shard_bits = 0;
  EXPECT_EQ(s.shard_file_name(0), "0.shard");
  // The minishard index is [3, n] uint64: delta ids, delta offsets from the previous end, sizes.
  const std::string mi = encode_minishard_index({{5, 0, 10}, {9, 10, 4}, {12, 20, 1}});
  std::uint64_t v[9];
  ASSERT_EQ(mi.size(), sizeof v);
  std::memcpy(v, mi.data(), sizeof v);
  const std::uint64_t want[9] = {5, 4, 3, 0, 0, 6, 10, 4, 1};
  for (int i = 0; i < 9; ++i) EXPECT_EQ(v[i], want[i]) << i;
}

}  // namespace
}  // namespace brickserve
