// brick-serve's HTTP/1.1 server on GNU libmicrohttpd (Debian
// libmicrohttpd-dev). Why not cpp-httplib 0.11.4 (Debian 12): it reads a
// request line or header line of any length into memory before checking it,
// accepts any number of header lines, has no limit on concurrent connections
// (its thread pool queues accepted sockets without bound), answers a Range
// header it cannot parse (an unknown unit, which RFC 9110 says to ignore)
// with 416 before any handler runs, and applies ranges of content providers
// wrongly (suffix ranges become negative offsets; multipart totals say 0).
// libmicrohttpd bounds each connection's memory (request line + headers),
// the number of connections and their idle time, parses strictly, and lets
// us answer ranges, conditionals and CORS ourselves (http/response_plan.hpp).
//
// Threads: a pool of `threads` epoll loops, each serving its share of the
// connections; a handler decodes a brick on the loop's thread (the shared
// BrickCache makes concurrent requests for one brick decode it once).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "brickfmt/status.hpp"
#include "router.hpp"

namespace brickserve {

struct ServerOptions {
  std::string bind = "127.0.0.1";  // an IPv4 or IPv6 address
  std::uint16_t port = 0;          // 0: the system picks one
  unsigned threads = 0;            // 0: the number of cores (at least 2)
  unsigned max_connections = 256;
  unsigned max_requests_per_connection = 1000;
  std::size_t max_header_bytes = 16384;  // request line + headers of one request
  unsigned idle_timeout_seconds = 30;
  int gzip_level = 1;  // 0: never gzip
  bool log = false;    // one line per request on stderr
};

class HttpServer {
 public:
  // Starts listening and serving on background threads. Errors: kIo (the
  // address cannot be bound), kInvalidArgument (a bad --bind address).
  static brickfmt::Result<std::unique_ptr<HttpServer>> start(const ServerOptions& options, Router& router,
                                                             ServerCounters& counters);
  ~HttpServer();
  std::uint16_t port() const;
  // "http://127.0.0.1:PORT" ("http://[::1]:PORT" for IPv6).
  std::string base_url() const;
  void stop();

  struct Impl;

 private:
  explicit HttpServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace brickserve
