#include "http_server.hpp"

#include <arpa/inet.h>
#include <microhttpd.h>
#include <netinet/in.h>

#include <algorithm>
#include <chrono>
#include <cstdarg>
#include <cstring>
#include <mutex>
#include <thread>

namespace brickserve {

using namespace brickfmt;

struct HttpServer::Impl {
  ServerOptions options;
  Router* router = nullptr;
  ServerCounters* counters = nullptr;
  MHD_Daemon* daemon = nullptr;
  std::uint16_t port = 0;
  std::mutex log_mutex;
};

namespace {

constexpr const char* kExposeHeaders =
    "Content-Range, Content-Length, Content-Encoding, ETag, Last-Modified, Accept-Ranges";
constexpr const char* kAllowMethods = "GET, HEAD, OPTIONS";
constexpr const char* kAllowHeaders = "Range, If-Range, If-None-Match, If-Modified-Since, Accept-Encoding";

// The path arrives undecoded: split_request_path decodes it exactly once, and
// rejects what must not be decoded (%2F, %00, ...).
std::size_t keep_escaped(void*, MHD_Connection*, char* s) { return std::strlen(s); }

void notify_connection(void*, MHD_Connection*, void** socket_context, enum MHD_ConnectionNotificationCode code) {
  if (code == MHD_CONNECTION_NOTIFY_STARTED) {
    *socket_context = new unsigned(0);
  } else if (code == MHD_CONNECTION_NOTIFY_CLOSED) {
    delete static_cast<unsigned*>(*socket_context);
    *socket_context = nullptr;
  }
}

std::string header(MHD_Connection* c, const char* name) {
  const char* v = MHD_lookup_connection_value(c, MHD_HEADER_KIND, name);
  return v ? v : "";
}

const int kRefused = 0;  // the request context of a refused request

// Reads the plan's segments in order for MHD's content-reader callback.
struct BodyStream {
  ResponsePlan plan;
  bool failed = false;
};

ssize_t read_body(void* cls, std::uint64_t pos, char* buf, std::size_t max) {
  auto* s = static_cast<BodyStream*>(cls);
  std::uint64_t at = 0;
  for (const Segment& seg : s->plan.segments) {
    const std::uint64_t n = seg.size();
    if (pos < at + n) {
      const std::uint64_t off = pos - at;
      const std::size_t len = static_cast<std::size_t>(std::min<std::uint64_t>(max, n - off));
      if (!seg.source) {
        std::memcpy(buf, seg.literal.data() + off, len);
      } else if (!seg.source->read(seg.offset + off, std::span<char>(buf, len))) {
        s->failed = true;
        return MHD_CONTENT_READER_END_WITH_ERROR;
      }
      return static_cast<ssize_t>(len);
    }
    at += n;
  }
  return MHD_CONTENT_READER_END_OF_STREAM;
}

void free_body(void* cls) { delete static_cast<BodyStream*>(cls); }

std::string printable(const char* s) {
  std::string out;
  for (; *s && out.size() < 300; ++s) {
    const unsigned char c = static_cast<unsigned char>(*s);
    if (c < 0x20 || c >= 0x7f || c == '"') {
      char b[5];
      std::snprintf(b, sizeof b, "\\x%02x", c);
      out += b;
    } else {
      out.push_back(*s);
    }
  }
  return out;
}

std::string client_address(MHD_Connection* c) {
  const MHD_ConnectionInfo* info = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
  if (!info || !info->client_addr) return "-";
  char buf[INET6_ADDRSTRLEN] = "-";
  if (info->client_addr->sa_family == AF_INET) {
    inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(info->client_addr)->sin_addr, buf, sizeof buf);
  } else if (info->client_addr->sa_family == AF_INET6) {
    inet_ntop(AF_INET6, &reinterpret_cast<const sockaddr_in6*>(info->client_addr)->sin6_addr, buf, sizeof buf);
  }
  return buf;
}

MHD_Result answer(void* cls, MHD_Connection* connection, const char* url, const char* method, const char* version,
                  const char* upload_data, std::size_t* upload_data_size, void** req_cls) {
  (void)version;
  (void)upload_data;
  auto* impl = static_cast<HttpServer::Impl*>(cls);
  const auto started = std::chrono::steady_clock::now();
  const std::string m = method;
  const bool has_body = !header(connection, "Content-Length").empty() && header(connection, "Content-Length") != "0";
  const bool chunked = !header(connection, "Transfer-Encoding").empty();
  // MHD calls twice: once when the headers are in, again when the request is
  // complete. Answering on the first call would make MHD close the connection
  // (the request is not finished), so GET and friends answer on the second; a
  // request with a body is refused on the first, and its connection closed.
  if (*req_cls == nullptr && !(has_body || chunked)) {
    *req_cls = impl;
    return MHD_YES;
  }
  if (*req_cls != nullptr && *upload_data_size != 0) {
    *upload_data_size = 0;  // a body we refused: drop what arrives
    return MHD_YES;
  }
  if (*req_cls == &kRefused) return MHD_YES;
  *req_cls = (has_body || chunked) ? const_cast<int*>(&kRefused) : static_cast<void*>(impl);
  impl->counters->requests++;

  Resource resource;
  ResponsePlan plan;
  PlanOptions plan_options;
  plan_options.gzip_level = impl->options.gzip_level;
  RequestHeaders rh;
  rh.method = m;
  bool close = false;
  if (has_body || chunked) {
    plan = plan_response(rh, error_resource(413, "request bodies are not accepted"), plan_options);
    close = true;
  } else if (m == "OPTIONS") {
    plan.status = 204;
    plan.headers.emplace_back("Allow", kAllowMethods);
    if (!header(connection, "Access-Control-Request-Method").empty()) {
      plan.headers.emplace_back("Access-Control-Allow-Methods", kAllowMethods);
      plan.headers.emplace_back("Access-Control-Allow-Headers", kAllowHeaders);
      plan.headers.emplace_back("Access-Control-Max-Age", "86400");
    }
  } else if (m != "GET" && m != "HEAD") {
    Resource r = error_resource(405, "brick-serve is read-only: GET, HEAD and OPTIONS only");
    r.extra_headers.emplace_back("Allow", kAllowMethods);
    plan = plan_response(rh, std::move(r), plan_options);
  } else {
    rh.range = header(connection, "Range");
    rh.if_range = header(connection, "If-Range");
    rh.if_none_match = header(connection, "If-None-Match");
    rh.if_modified_since = header(connection, "If-Modified-Since");
    rh.accept_encoding = header(connection, "Accept-Encoding");
    plan = plan_response(rh, impl->router->route(split_request_path(url)), plan_options);
  }

  const MHD_ConnectionInfo* ci = MHD_get_connection_info(connection, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
  if (ci && ci->socket_context) {
    unsigned* served = static_cast<unsigned*>(ci->socket_context);
    if (++*served >= impl->options.max_requests_per_connection) close = true;
  }

  const int status = plan.status;
  const std::uint64_t length = plan.content_length;
  const HeaderList headers = plan.headers;
  MHD_Response* response = nullptr;
  if (length == 0) {
    response = MHD_create_response_from_buffer(0, const_cast<char*>(""), MHD_RESPMEM_PERSISTENT);
  } else {
    auto* stream = new BodyStream{std::move(plan), false};
    response = MHD_create_response_from_callback(length, 64 * 1024, read_body, stream, free_body);
    if (!response) delete stream;
  }
  if (!response) return MHD_NO;
  for (const auto& [k, v] : headers) MHD_add_response_header(response, k.c_str(), v.c_str());
  MHD_add_response_header(response, "Access-Control-Allow-Origin", "*");
  MHD_add_response_header(response, "Access-Control-Expose-Headers", kExposeHeaders);
  MHD_add_response_header(response, "X-Content-Type-Options", "nosniff");
  if (close) MHD_add_response_header(response, "Connection", "close");
  const MHD_Result rc = MHD_queue_response(connection, static_cast<unsigned>(status), response);
  MHD_destroy_response(response);

  impl->counters->by_class[std::min(5, std::max(1, status / 100))]++;
  if (m != "HEAD") impl->counters->bytes_sent += length;
  if (impl->options.log) {
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
    std::lock_guard<std::mutex> lock(impl->log_mutex);
    std::fprintf(stderr, "%s \"%s %s\" %d %llu %.2fms\n", client_address(connection).c_str(), printable(method).c_str(),
                 printable(url).c_str(), status, static_cast<unsigned long long>(m == "HEAD" ? 0 : length), ms);
  }
  return rc;
}

void log_library_message(void* cls, const char* fmt, va_list ap) {
  auto* impl = static_cast<HttpServer::Impl*>(cls);
  if (!impl->options.log) return;
  std::lock_guard<std::mutex> lock(impl->log_mutex);
  std::fprintf(stderr, "brick-serve: libmicrohttpd: ");
  std::vfprintf(stderr, fmt, ap);
}

}  // namespace

HttpServer::HttpServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HttpServer::~HttpServer() { stop(); }

std::uint16_t HttpServer::port() const { return impl_->port; }

std::string HttpServer::base_url() const {
  const bool v6 = impl_->options.bind.find(':') != std::string::npos;
  const std::string host = v6 ? "[" + impl_->options.bind + "]" : impl_->options.bind;
  return "http://" + host + ":" + std::to_string(impl_->port);
}

void HttpServer::stop() {
  if (impl_ && impl_->daemon) {
    MHD_stop_daemon(impl_->daemon);
    impl_->daemon = nullptr;
  }
}

Result<std::unique_ptr<HttpServer>> HttpServer::start(const ServerOptions& options, Router& router,
                                                      ServerCounters& counters) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->router = &router;
  impl->counters = &counters;
  sockaddr_storage addr{};
  unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_ERROR_LOG;
  flags |= MHD_is_feature_supported(MHD_FEATURE_EPOLL) == MHD_YES ? MHD_USE_EPOLL : MHD_USE_POLL;
  if (options.bind.find(':') != std::string::npos) {
    auto* a6 = reinterpret_cast<sockaddr_in6*>(&addr);
    a6->sin6_family = AF_INET6;
    a6->sin6_port = htons(options.port);
    if (inet_pton(AF_INET6, options.bind.c_str(), &a6->sin6_addr) != 1) {
      return invalid_argument("--bind " + options.bind + ": not an IPv4 or IPv6 address");
    }
    flags |= MHD_USE_IPv6;
  } else {
    auto* a4 = reinterpret_cast<sockaddr_in*>(&addr);
    a4->sin_family = AF_INET;
    a4->sin_port = htons(options.port);
    if (inet_pton(AF_INET, options.bind.c_str(), &a4->sin_addr) != 1) {
      return invalid_argument("--bind " + options.bind + ": not an IPv4 or IPv6 address");
    }
  }
  unsigned threads = options.threads;
  if (threads == 0) threads = std::max(2u, std::thread::hardware_concurrency());
  // The connection's memory pool holds the request line and headers (and MHD's
  // own bookkeeping); a request that does not fit is answered 431 or 414.
  const std::size_t pool = options.max_header_bytes + 4096;
  impl->daemon = MHD_start_daemon(flags, options.port, nullptr, nullptr, &answer, impl.get(),
                                  MHD_OPTION_EXTERNAL_LOGGER, &log_library_message, impl.get(), MHD_OPTION_SOCK_ADDR,
                                  &addr, MHD_OPTION_THREAD_POOL_SIZE, threads, MHD_OPTION_CONNECTION_LIMIT,
                                  options.max_connections, MHD_OPTION_CONNECTION_TIMEOUT, options.idle_timeout_seconds,
                                  MHD_OPTION_CONNECTION_MEMORY_LIMIT, pool, MHD_OPTION_UNESCAPE_CALLBACK, &keep_escaped,
                                  nullptr, MHD_OPTION_NOTIFY_CONNECTION, &notify_connection, nullptr,
                                  MHD_OPTION_STRICT_FOR_CLIENT, 1, MHD_OPTION_LISTEN_BACKLOG_SIZE, 128, MHD_OPTION_END);
  if (!impl->daemon) {
    return io_error("cannot listen on " + options.bind + " port " + std::to_string(options.port) +
                    " (in use, or not an address of this machine?)");
  }
  const MHD_DaemonInfo* info = MHD_get_daemon_info(impl->daemon, MHD_DAEMON_INFO_BIND_PORT);
  impl->port = info ? info->port : options.port;
  return std::unique_ptr<HttpServer>(new HttpServer(std::move(impl)));
}

}  // namespace brickserve
