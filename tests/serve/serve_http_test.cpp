// brick-serve's HTTP contract, against a real server on a free loopback port:
// files by range, HEAD, 416, ETag/conditionals, CORS, gzip, the virtual views'
// chunks against the reader, traversal attempts, malformed requests, limits
// and concurrent clients. Loopback only; every loop is bounded.
#include <gtest/gtest.h>
#include <zlib.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "brickfmt/builder.hpp"
#include "http_client.hpp"
#include "http_server.hpp"
#include "memory_source.hpp"

namespace brickserve {
namespace {

using namespace brickfmt;
using testing::Connection;
using testing::get_request;
using testing::HttpResponse;
using testing::request;
namespace fs = std::filesystem;

std::string read_all(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

std::string gunzip(const std::string& in) {
  z_stream z{};
  inflateInit2(&z, 15 + 16);
  std::string out;
  char buf[65536];
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  z.avail_in = static_cast<uInt>(in.size());
  int rc;
  do {
    z.next_out = reinterpret_cast<Bytef*>(buf);
    z.avail_out = sizeof buf;
    rc = inflate(&z, Z_NO_FLUSH);
    out.append(buf, sizeof buf - z.avail_out);
  } while (rc == Z_OK);
  inflateEnd(&z);
  return rc == Z_STREAM_END ? out : "<bad gzip>";
}

// A 37 × 29 × 23 uint16 ramp in 16 × 16 × 8 bricks (ghost 1): edge bricks on every axis.
class ServeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new brickfmt::testing::TempDir();
    root_ = dir_->path() / "root";
    fs::create_directories(root_);
    VolumeDesc d;
    d.dims = {37, 29, 23};
    d.type = VoxelType::kU16;
    d.spacing = {0.5, 0.5, 2.0};
    set_metadata(d.metadata, "spatial_units", "mm");
    std::vector<std::uint16_t> v(product(d.dims));
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint16_t>(i * 7 % 65521);
    brickfmt::testing::MemorySource src(d, brickfmt::testing::to_bytes(v));
    BuildOptions o;
    o.brick_inner = {16, 16, 8};
    o.ghost = 1;
    o.chain.codec = {CodecId::kZstd, 3};
    ASSERT_TRUE(build_file(src, o, (root_ / "ramp.brick").string()).is_ok());
    // Touched only by the decode-once test, so its cache starts cold.
    ASSERT_TRUE(build_file(src, o, (root_ / "fresh.brick").string()).is_ok());
    // Outside the root, reachable only through a symlink inside it: must not be served.
    ASSERT_TRUE(build_file(src, o, (dir_->path() / "secret.brick").string()).is_ok());
    fs::create_symlink(dir_->path() / "secret.brick", root_ / "outside.brick");
    fs::create_directories(dir_->path() / "web" / "sub");
    std::ofstream(dir_->path() / "web" / "index.html") << "<html>viewer</html>";
    std::ofstream(dir_->path() / "web" / "sub" / "index.html") << "sub";
    std::ofstream(dir_->path() / "web" / "app.js") << "console.log(1)";
    std::ofstream(dir_->path() / "private.txt") << "private";
    fs::create_symlink(dir_->path() / "private.txt", dir_->path() / "web" / "leak.txt");

    auto cat = Catalog::open({root_.string()}, 64 << 20, {kReservedPrefix, kWebPrefix}, &warnings_);
    ASSERT_TRUE(cat.is_ok()) << cat.status().message();
    catalog_ = new Catalog(std::move(*cat));
    auto web = WebRoot::open((dir_->path() / "web").string());
    ASSERT_TRUE(web.is_ok());
    web_ = new WebRoot(std::move(*web));
    counters_ = new ServerCounters();
    router_ = new Router(*catalog_, web_, *counters_);
    ServerOptions opt;
    opt.threads = 4;
    opt.max_requests_per_connection = 5;
    opt.max_connections = 24;
    opt.max_header_bytes = 8192;
    auto s = HttpServer::start(opt, *router_, *counters_);
    ASSERT_TRUE(s.is_ok()) << s.status().message();
    server_ = s->release();
    router_->set_base_url(server_->base_url());
    port_ = server_->port();
    file_ = read_all((root_ / "ramp.brick").string());
  }
  static void TearDownTestSuite() {
    delete server_;
    delete router_;
    delete counters_;
    delete web_;
    delete catalog_;
    delete dir_;
  }
  static HttpResponse get(const std::string& path, const std::string& headers = "") {
    return request(port_, get_request(path, headers));
  }
  static const Reader& reader() { return *catalog_->find("ramp")->reader; }

  static inline brickfmt::testing::TempDir* dir_ = nullptr;
  static inline fs::path root_;
  static inline std::vector<std::string> warnings_;
  static inline Catalog* catalog_ = nullptr;
  static inline WebRoot* web_ = nullptr;
  static inline ServerCounters* counters_ = nullptr;
  static inline Router* router_ = nullptr;
  static inline HttpServer* server_ = nullptr;
  static inline int port_ = 0;
  static inline std::string file_;
};

TEST_F(ServeTest, WholeFileAndHead) {
  const auto r = get("/ramp.brick");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body, file_);
  EXPECT_EQ(r.header("content-length"), std::to_string(file_.size()));
  EXPECT_EQ(r.header("accept-ranges"), "bytes");
  EXPECT_FALSE(r.header("etag").empty());
  EXPECT_FALSE(r.header("last-modified").empty());
  const auto h = request(port_, get_request("/ramp.brick", "", "HEAD"), true);
  EXPECT_EQ(h.status, 200);
  EXPECT_EQ(h.header("content-length"), std::to_string(file_.size()));
  EXPECT_EQ(h.header("etag"), r.header("etag"));
}

TEST_F(ServeTest, SingleSuffixAndMultipleRanges) {
  auto r = get("/ramp.brick", "Range: bytes=0-63\r\n");  // the superblock
  EXPECT_EQ(r.status, 206);
  EXPECT_EQ(r.body, file_.substr(0, 64));
  EXPECT_EQ(r.header("content-range"), "bytes 0-63/" + std::to_string(file_.size()));
  r = get("/ramp.brick", "Range: bytes=-100\r\n");
  EXPECT_EQ(r.body, file_.substr(file_.size() - 100));
  r = get("/ramp.brick", "Range: bytes=4096-\r\n");
  EXPECT_EQ(r.body, file_.substr(4096));
  // One brick's stored bytes, located through the index as a browser reader would.
  const BrickRecord& rec = reader().brick(0, {1, 1, 1});
  ASSERT_GT(rec.stored_bytes, 0u);
  r = get("/ramp.brick", "Range: bytes=" + std::to_string(rec.offset) + "-" +
                             std::to_string(rec.offset + rec.stored_bytes - 1) + "\r\n");
  EXPECT_EQ(r.body, file_.substr(rec.offset, rec.stored_bytes));
  std::vector<std::byte> stored;
  ASSERT_TRUE(reader().read_stored_bytes(0, {1, 1, 1}, &stored).is_ok());
  EXPECT_EQ(r.body, std::string(reinterpret_cast<const char*>(stored.data()), stored.size()));

  r = get("/ramp.brick", "Range: bytes=0-9,100-109\r\n");
  EXPECT_EQ(r.status, 206);
  const std::string ct = r.header("content-type");
  ASSERT_EQ(ct.rfind("multipart/byteranges; boundary=", 0), 0u) << ct;
  const std::string b = ct.substr(ct.find('=') + 1);
  const std::string total = std::to_string(file_.size());
  EXPECT_EQ(r.body, "--" + b + "\r\nContent-Type: application/octet-stream\r\nContent-Range: bytes 0-9/" + total +
                        "\r\n\r\n" + file_.substr(0, 10) + "\r\n--" + b +
                        "\r\nContent-Type: application/octet-stream\r\nContent-Range: bytes 100-109/" + total +
                        "\r\n\r\n" + file_.substr(100, 10) + "\r\n--" + b + "--\r\n");
}

TEST_F(ServeTest, UnsatisfiableAndIgnoredRanges) {
  auto r = get("/ramp.brick", "Range: bytes=" + std::to_string(file_.size()) + "-\r\n");
  EXPECT_EQ(r.status, 416);
  EXPECT_EQ(r.header("content-range"), "bytes */" + std::to_string(file_.size()));
  EXPECT_EQ(r.header("access-control-allow-origin"), "*");
  r = get("/ramp.brick", "Range: items=0-5\r\n");  // unknown unit: ignored
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body.size(), file_.size());
  r = get("/ramp.brick", "Range: bytes=9-3\r\n");  // invalid: ignored
  EXPECT_EQ(r.status, 200);
}

TEST_F(ServeTest, ETagsAndConditionals) {
  const auto r = get("/ramp.brick");
  const std::string etag = r.header("etag");
  auto c = get("/ramp.brick", "If-None-Match: " + etag + "\r\n");
  EXPECT_EQ(c.status, 304);
  EXPECT_TRUE(c.body.empty());
  EXPECT_EQ(c.header("etag"), etag);
  c = get("/ramp.brick", "If-Modified-Since: " + r.header("last-modified") + "\r\n");
  EXPECT_EQ(c.status, 304);
  c = get("/ramp.brick", "Range: bytes=0-1\r\nIf-Range: " + etag + "\r\n");
  EXPECT_EQ(c.status, 206);
  c = get("/ramp.brick", "Range: bytes=0-1\r\nIf-Range: \"stale\"\r\n");
  EXPECT_EQ(c.status, 200);
  EXPECT_EQ(c.body.size(), file_.size());
  // A virtual resource has its own tag, and revalidates too.
  const auto info = get("/ramp/precomputed/info");
  EXPECT_NE(info.header("etag"), etag);
  EXPECT_EQ(get("/ramp/precomputed/info", "If-None-Match: " + info.header("etag") + "\r\n").status, 304);
}

TEST_F(ServeTest, CorsOnEveryResponseAndPreflight) {
  for (const char* path : {"/ramp.brick", "/ramp/precomputed/info", "/nothing-here", "/"}) {
    const auto r = get(path, "Origin: http://viewer.example\r\n");
    EXPECT_EQ(r.header("access-control-allow-origin"), "*") << path;
    const std::string expose = r.header("access-control-expose-headers");
    for (const char* h : {"Content-Range", "Content-Length", "ETag"}) {
      EXPECT_NE(expose.find(h), std::string::npos) << path << " " << h;
    }
  }
  const auto p = request(port_, get_request("/ramp.brick",
                                            "Origin: http://viewer.example\r\nAccess-Control-Request-Method: GET\r\n"
                                            "Access-Control-Request-Headers: range\r\n",
                                            "OPTIONS"));
  EXPECT_EQ(p.status, 204);
  EXPECT_NE(p.header("access-control-allow-headers").find("Range"), std::string::npos);
  EXPECT_NE(p.header("access-control-allow-methods").find("GET"), std::string::npos);
  EXPECT_EQ(p.header("access-control-allow-origin"), "*");
}

TEST_F(ServeTest, PrecomputedChunksAreTheBricksWithoutGhosts) {
  const auto info = get("/ramp/precomputed/info");
  ASSERT_EQ(info.status, 200);
  const auto j = nlohmann::json::parse(info.body);
  EXPECT_EQ(j["data_type"], "uint16");
  EXPECT_EQ(j["scales"][0]["chunk_sizes"][0], nlohmann::json({16, 16, 8}));
  EXPECT_EQ(j["scales"][0]["resolution"], nlohmann::json({0.5e6, 0.5e6, 2e6}));
  for (std::size_t k = 0; k < reader().level_count(); ++k) {
    const Vec3u& g = reader().level(k).brick_grid;
    const Vec3u& dims = reader().level(k).dims;
    for (std::uint64_t i = 0; i < product(g); ++i) {
      const Vec3u p{i % g[0], i / g[0] % g[1], i / g[0] / g[1]};
      const Box box = brick_inner_box(dims, {16, 16, 8}, p);
      std::string name;
      for (int a = 0; a < 3; ++a) name += (a ? "_" : "") + std::to_string(box.lo[a]) + "-" + std::to_string(box.hi[a]);
      const auto r = get("/ramp/precomputed/" + std::to_string(k) + "/" + name);
      ASSERT_EQ(r.status, 200) << name;
      std::string want(box.voxels() * 2, '\0');
      ASSERT_TRUE(reader().read_box(k, box, std::as_writable_bytes(std::span(want.data(), want.size()))).is_ok());
      EXPECT_EQ(r.body, want) << k << " " << name;
    }
  }
  // Names that are not exactly a chunk's: 404.
  for (const char* bad :
       {"/ramp/precomputed/0/0-16_0-16_0-9", "/ramp/precomputed/0/0-16_0-16_00-8", "/ramp/precomputed/0/1-17_0-16_0-8",
        "/ramp/precomputed/0/0-16_0-16", "/ramp/precomputed/9/0-1_0-1_0-1", "/ramp/precomputed/01/0-16_0-16_0-8",
        "/ramp/precomputed/0/48-64_0-16_0-8"}) {
    EXPECT_EQ(get(bad).status, 404) << bad;
  }
}

TEST_F(ServeTest, ZarrChunksArePaddedBricks) {
  const auto arr = nlohmann::json::parse(get("/ramp/zarr/0/.zarray").body);
  EXPECT_EQ(arr["shape"], nlohmann::json({23, 29, 37}));
  EXPECT_EQ(arr["chunks"], nlohmann::json({8, 16, 16}));
  EXPECT_EQ(arr["dtype"], "<u2");
  EXPECT_EQ(arr["dimension_separator"], "/");
  const auto attrs = nlohmann::json::parse(get("/ramp/zarr/.zattrs").body);
  const auto& ds = attrs["multiscales"][0]["datasets"];
  EXPECT_EQ(ds.size(), reader().level_count());
  EXPECT_EQ(ds[1]["coordinateTransformations"][0]["scale"],
            nlohmann::json({reader().level(1).spacing[2], reader().level(1).spacing[1], reader().level(1).spacing[0]}));
  EXPECT_EQ(ds[1]["coordinateTransformations"][1]["translation"],
            nlohmann::json({reader().level(1).origin[2], reader().level(1).origin[1], reader().level(1).origin[0]}));
  // The corner chunk: 5 × 13 × 7 voxels inside, zero-padded to 16 × 16 × 8.
  const auto r = get("/ramp/zarr/0/2/1/2");
  ASSERT_EQ(r.status, 200);
  ASSERT_EQ(r.body.size(), 16u * 16 * 8 * 2);
  const Box box{{32, 16, 16}, {37, 29, 23}};
  std::vector<std::uint16_t> want(box.voxels());
  ASSERT_TRUE(reader().read_box(0, box, std::as_writable_bytes(std::span(want))).is_ok());
  for (std::uint64_t z = 0; z < 8; ++z) {
    for (std::uint64_t y = 0; y < 16; ++y) {
      for (std::uint64_t x = 0; x < 16; ++x) {
        std::uint16_t got;
        std::memcpy(&got, r.body.data() + ((z * 16 + y) * 16 + x) * 2, 2);
        const bool inside = x < 5 && y < 13 && z < 7;
        EXPECT_EQ(got, inside ? want[(z * 13 + y) * 5 + x] : 0) << x << "," << y << "," << z;
      }
    }
  }
  EXPECT_EQ(get("/ramp/zarr/0/3/0/0").status, 404);
  EXPECT_EQ(get("/ramp/zarr/0/0/0").status, 404);
  EXPECT_EQ(get("/ramp/zarr/0/.zgroup").status, 404);
}

TEST_F(ServeTest, GzipWhenAcceptedEqualsIdentity) {
  const std::string path = "/ramp/precomputed/0/0-16_0-16_0-8";
  const auto plain = get(path);
  const auto z = get(path, "Accept-Encoding: gzip\r\n");
  EXPECT_EQ(z.header("content-encoding"), "gzip");
  EXPECT_EQ(z.header("vary"), "Accept-Encoding");
  EXPECT_NE(z.header("etag"), plain.header("etag"));
  EXPECT_EQ(gunzip(z.body), plain.body);
  EXPECT_EQ(get("/ramp.brick", "Accept-Encoding: gzip\r\n").header("content-encoding"), "");  // files as they are
}

TEST_F(ServeTest, TraversalAttemptsNeverLeaveTheRoot) {
  bool warned = false;
  for (const auto& w : warnings_) warned |= w.find("outside.brick") != std::string::npos;
  EXPECT_TRUE(warned);
  EXPECT_EQ(get("/outside.brick").status, 404);  // a symlink out of the root
  EXPECT_EQ(get("/outside/precomputed/info").status, 404);
  for (const char* bad : {"/../secret.brick", "/%2e%2e/secret.brick", "/ramp%2F..%2F..%2Fsecret.brick",
                          "/..%5csecret.brick", "/ramp.brick%00.txt", "//secret.brick", "/web/../private.txt",
                          "/web/%2e%2e/private.txt", "/web/..%2Fprivate.txt"}) {
    const auto r = get(bad);
    EXPECT_EQ(r.status, 400) << bad;
    EXPECT_EQ(r.body.find("BRICKFMT"), std::string::npos) << bad;
  }
  // Absolute-form and authority-form targets, and absolute file paths.
  EXPECT_EQ(request(port_, "GET http://127.0.0.1/ramp.brick HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n").status,
            400);
  EXPECT_GE(request(port_, "GET /etc/passwd HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n").status, 400);
  EXPECT_EQ(get("/web/leak.txt").status, 404);  // a symlink out of the web root
  EXPECT_EQ(get("/web/").body, "<html>viewer</html>");
  EXPECT_EQ(get("/web/sub/").body, "sub");
  const auto js = get("/web/app.js");
  EXPECT_EQ(js.body, "console.log(1)");
  EXPECT_EQ(js.header("content-type"), "text/javascript; charset=utf-8");
  EXPECT_EQ(get("/web/app.js", "Range: bytes=0-6\r\n").body, "console");
}

TEST_F(ServeTest, MalformedRequestsGet4xxAndTheServerLives) {
  const std::string big(20000, 'a');
  const std::vector<std::string> bad = {
      "GARBAGE\r\n\r\n",
      "GET /\r\n\r\n",
      "GET / HTTP/1.1\r\n\r\n",  // HTTP/1.1 without Host
      "GET / HTTP/1.1\r\nHost: x\r\nNoColonHere\r\n\r\n",
      "GET / HTTP/1.1\r\nHost: x\r\nX-Big: " + big + "\r\n\r\n",
      "GET /" + big + " HTTP/1.1\r\nHost: x\r\n\r\n",
      std::string("GET /a\0b HTTP/1.1\r\nHost: x\r\n\r\n", 30),
      "GET / HTTP/9.9\r\nHost: x\r\n\r\n",
      "GET / HTTP/1.1\r\nHost: x\r\n Folded: continuation\r\n\r\n",
  };
  for (const std::string& raw : bad) {
    const auto r = request(port_, raw);
    // A 4xx answer (505 for an HTTP version it does not speak), or the
    // connection closed without one: never a success, never a crash.
    if (r.status != 0) {
      EXPECT_GE(r.status, 400) << raw.substr(0, 40);
      EXPECT_TRUE(r.status < 500 || r.status == 505) << raw.substr(0, 40) << " " << r.status;
    }
  }
  auto r = request(port_, "POST /ramp.brick HTTP/1.1\r\nHost: x\r\nContent-Length: 3\r\nConnection: close\r\n\r\nabc");
  EXPECT_EQ(r.status, 413);
  r = request(port_, get_request("/ramp.brick", "", "DELETE"));
  EXPECT_EQ(r.status, 405);
  EXPECT_EQ(r.header("allow"), "GET, HEAD, OPTIONS");
  EXPECT_EQ(get("/").status, 200);  // still serving
}

TEST_F(ServeTest, RequestsPerConnectionAreBounded) {
  Connection c(port_);
  ASSERT_TRUE(c.connected());
  std::string five;
  for (int i = 0; i < 5; ++i) five += "GET /ramp/zarr/.zgroup HTTP/1.1\r\nHost: x\r\n\r\n";
  ASSERT_TRUE(c.send(five));
  for (int i = 0; i < 5; ++i) {
    const auto r = c.read_response();
    EXPECT_EQ(r.status, 200) << i;
    if (i < 4) {
      EXPECT_NE(r.header("connection"), "close") << i;
    } else {
      EXPECT_EQ(r.header("connection"), "close");
    }
  }
  EXPECT_TRUE(c.closed_by_server());
}

TEST_F(ServeTest, ConnectionsAreBounded) {
  // 24 connections allowed: hold them open; the next ones are closed unanswered.
  std::vector<std::unique_ptr<Connection>> held;
  for (int i = 0; i < 24; ++i) {
    held.push_back(std::make_unique<Connection>(port_));
    ASSERT_TRUE(held.back()->connected());
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  Connection extra(port_);
  if (extra.connected()) {
    extra.send(get_request("/"));
    EXPECT_EQ(extra.read_response().status, 0);
  }
  held.clear();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(get("/").status, 200);
}

TEST_F(ServeTest, ConcurrentClientsDecodeABrickOnce) {
  BrickCache& cache = *catalog_->find("fresh")->cache;
  const std::string path = "/fresh/precomputed/0/16-32_16-29_8-16";
  const auto before = cache.counters();
  std::vector<std::string> bodies(16);
  std::vector<std::thread> threads;
  for (int t = 0; t < 16; ++t) {
    threads.emplace_back([&, t] { bodies[t] = get(path).body; });
  }
  for (auto& t : threads) t.join();
  const auto after = cache.counters();
  EXPECT_EQ(after.misses - before.misses, 1u);  // one decode for sixteen requests
  for (const auto& b : bodies) EXPECT_EQ(b, bodies[0]);
  EXPECT_EQ(bodies[0].size(), 16u * 13 * 8 * 2);

  // Many clients, many chunks, keep-alive: every answer right.
  std::atomic<int> wrong{0};
  threads.clear();
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 20; ++i) {
        const int k = (t + i) % 3;
        const auto r = get("/ramp/zarr/0/" + std::to_string(k) + "/0/0");
        if (r.status != 200 || r.body.size() != 16u * 16 * 8 * 2) ++wrong;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(wrong.load(), 0);
}

TEST_F(ServeTest, IndexAndStats) {
  const auto j = nlohmann::json::parse(get("/").body);
  ASSERT_EQ(j["datasets"].size(), 2u);  // fresh, ramp (sorted); not outside
  EXPECT_EQ(j["datasets"][1]["name"], "ramp");
  EXPECT_EQ(j["datasets"][1]["neuroglancer"],
            "precomputed://http://127.0.0.1:" + std::to_string(port_) + "/ramp/precomputed");
  const auto s = nlohmann::json::parse(get("/_brick-serve/stats").body);
  EXPECT_GT(s["requests"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(s["datasets"][1]["name"], "ramp");
}

}  // namespace
}  // namespace brickserve
