// brick-serve: .brick files over HTTP/1.1, as themselves (byte ranges) and as
// virtual Neuroglancer precomputed and OME-Zarr 0.4 volumes. Read-only.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <thread>

#include "cli_common.hpp"
#include "cli_parse.hpp"
#include "http_server.hpp"

using namespace brickcli;
using namespace brickserve;

namespace {
constexpr const char* kBuiltinWeb = "@builtin-viewer";  // what --web without =DIR sets
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "brick-serve: serve .brick files over HTTP — the files by range, and each as a virtual\n"
      "Neuroglancer precomputed volume and OME-Zarr 0.4 image. Read-only; loopback by default."};
  app.footer(std::string(
                 "\nURLs (NAME = the file name without .brick):\n"
                 "  /NAME.brick                         the file (GET, HEAD, Range, ETag, CORS)\n"
                 "  /NAME/precomputed                   Neuroglancer: precomputed://http://HOST:PORT/NAME/precomputed\n"
                 "  /NAME/zarr                          OME-Zarr 0.4: zarr://http://HOST:PORT/NAME/zarr\n"
                 "  /web/...                            files of --web (the viewer) or --web=DIR\n"
                 "  /  and  /_brick-serve/stats         JSON index; request and cache counters\n\n"
                 "Examples:\n"
                 "  brick-serve ct.brick                       serve one file on 127.0.0.1 (port printed)\n"
                 "  brick-serve data/ --port 8080 --log        every *.brick in data/\n"
                 "  brick-serve ct.brick --port 0 --json       print the URLs as JSON, for scripts\n"
                 "  brick-serve --web ct.brick                 also the WebGL2 viewer: prints its URL per file\n"
                 "  brick-serve ct.brick --web=site/           also the files of site/ at /web/\n\n"
                 "It runs until interrupted (Ctrl-C, SIGTERM), then exits 0.\n") +
             kExitCodeHelp);
  std::vector<std::string> paths;
  ServerOptions opt;
  std::string cache = "512MiB", web;
  bool json = false, quiet = false;
  unsigned port = 0;
  app.add_option("paths", paths, ".brick files and directories of them")->required();
  app.add_option("--bind", opt.bind, "address to listen on (default 127.0.0.1; 0.0.0.0 or :: for every interface)");
  app.add_option("--port", port, "TCP port; 0 picks a free one and prints it (default 0)")
      ->check(CLI::Range(0u, 65535u));
  app.add_option("--cache", cache, "decoded-brick cache, shared by all connections, split between files (512MiB)");
  app.add_option("--threads", opt.threads, "server threads (default: all cores, at least 2)");
  app.add_option("--max-connections", opt.max_connections, "concurrent connections (256)")
      ->check(CLI::Range(1u, 65536u));
  app.add_option("--max-requests-per-connection", opt.max_requests_per_connection,
                 "requests on one keep-alive connection before it is closed (1000)")
      ->check(CLI::Range(1u, 1u << 30));
  app.add_option("--max-header-bytes", opt.max_header_bytes, "request line + headers of one request (16384)")
      ->check(CLI::Range(1024, 1 << 20));
  app.add_option("--timeout", opt.idle_timeout_seconds, "seconds an idle connection is kept (30)")
      ->check(CLI::Range(1u, 3600u));
  app.add_option("--gzip", opt.gzip_level, "gzip level for virtual chunks and JSON when accepted; 0: off (1)")
      ->check(CLI::Range(0, 9));
  // A flag with an optional value (--web, --web=DIR), so that `--web ct.brick` serves ct.brick.
  app.add_flag("--web{" + std::string(kBuiltinWeb) + "}", web,
               "serve the browser viewer at /web/viewer/ (and print its URL per file); --web=DIR: the files of DIR at "
               "/web/ (index.html for /web/)");
  app.add_flag("--log", opt.log, "one line per request on stderr");
  app.add_flag("--json", json, "print the URLs as one JSON object on stdout when listening");
  app.add_flag("-q,--quiet", quiet, "print nothing at start-up (errors still go to stderr)");
  app.set_version_flag("--version", version_string());
  if (auto stop = parse_command_line(app, argc, argv)) return *stop;
  auto fail = [](const brickfmt::Status& s) { return report_failure("brick-serve", s); };
  opt.port = static_cast<std::uint16_t>(port);
  const auto cache_bytes = parse_size(cache);
  if (!cache_bytes) return fail(brickfmt::invalid_argument("--cache: not a size: '" + cache + "'"));

  std::optional<WebRoot> web_root;
  if (web == kBuiltinWeb) {
    auto dir = default_web_dir(argv[0]);
    if (!dir) return fail(dir.status());
    web = *dir;
  }
  if (!web.empty()) {
    auto w = WebRoot::open(web);
    if (!w) return fail(w.status());
    web_root.emplace(std::move(*w));
  }
  std::vector<std::string> warnings;
  std::vector<std::string> reserved{kReservedPrefix};
  if (web_root) reserved.push_back(kWebPrefix);
  auto catalog = Catalog::open(paths, *cache_bytes, reserved, &warnings);
  if (!catalog) return fail(catalog.status());
  for (const auto& w : warnings) std::fprintf(stderr, "brick-serve: warning: %s\n", w.c_str());

  install_interrupt_handler();
  ServerCounters counters;
  Router router(*catalog, web_root ? &*web_root : nullptr, counters);
  auto server = HttpServer::start(opt, router, counters);
  if (!server) return fail(server.status());
  router.set_base_url((*server)->base_url());
  if (json) {
    std::cout << router.index().dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << std::endl;
  } else if (!quiet) {
    std::printf("brick-serve: listening on %s/ (Ctrl-C to stop)\n", router.base_url().c_str());
    for (const auto& d : catalog->datasets()) {
      const std::string base = router.base_url() + "/" + d->name;
      std::printf(
          "  %s\n    file         %s.brick\n    neuroglancer precomputed://%s/precomputed\n"
          "    ome-zarr     zarr://%s/zarr\n",
          d->name.c_str(), base.c_str(), base.c_str(), base.c_str());
      if (web_root && web_root->has_viewer())
        std::printf("    viewer       %s/web/viewer/?url=/%s.brick\n", router.base_url().c_str(), d->name.c_str());
      for (const auto& w : d->precomputed->warnings()) std::printf("    note: %s\n", w.c_str());
    }
    if (web_root) std::printf("  web page      %s/web/\n", router.base_url().c_str());
    std::fflush(stdout);
  }
  while (!interrupted()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  (*server)->stop();
  return kExitOk;
}
