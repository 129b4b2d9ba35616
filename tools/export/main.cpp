// brick-export: write the web views of a .brick file as static trees.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include "atomic_directory.hpp"
#include "cli_common.hpp"
#include "cli_parse.hpp"
#include "export_writer.hpp"

using namespace brickcli;
using namespace brickexport;

int main(int argc, char** argv) {
  CLI::App app{
      "brick-export: write a .brick file as a static Neuroglancer precomputed volume (unsharded or\n"
      "sharded) or OME-Zarr 0.4 image — the same views brick-serve serves — for object stores and\n"
      "plain web servers. The tree is built beside DIR and renamed into place when complete."};
  app.footer(std::string("\nExamples:\n"
                         "  brick-export ct.brick --to precomputed ct-precomputed\n"
                         "  brick-export ct.brick --to precomputed ct-sharded --sharded --hash murmurhash3_x86_128\n"
                         "  brick-export ct.brick --to ome-zarr ct.zarr --memory 256MiB\n\n"
                         "Then e.g. `python3 -m http.server` in the parent directory and open\n"
                         "precomputed://http://127.0.0.1:8000/ct-precomputed in Neuroglancer (the server must send\n"
                         "CORS headers for a page on another origin; brick-serve does).\n") +
             kExitCodeHelp);
  std::string path, output, to, memory, hash = "identity", compress = "gzip";
  ExportOptions opt;
  bool force = false, quiet = false, json = false;
  app.add_option("file", path, ".brick file")->required();
  app.add_option("output", output, "the directory to write (must not exist, unless --force)");
  app.add_option("-o,--output-dir", output, "the same, as an option");
  app.add_option("--to", to, "precomputed | ome-zarr")->required()->check(CLI::IsMember({"precomputed", "ome-zarr"}));
  app.add_flag("--sharded", opt.sharded,
               "precomputed: neuroglancer_uint64_sharded_v1 shards instead of one file per chunk");
  app.add_option("--shard-bits", opt.shard_bits, "sharded: bits of the hashed chunk id that pick the shard (auto)")
      ->check(CLI::Range(0, 40));
  app.add_option("--minishard-bits", opt.minishard_bits, "sharded: bits that pick the minishard (auto)")
      ->check(CLI::Range(0, 24));
  app.add_option("--preshift-bits", opt.preshift_bits, "sharded: low chunk-id bits not hashed (auto)")
      ->check(CLI::Range(0, 63));
  app.add_option("--hash", hash, "sharded: identity | murmurhash3_x86_128 (identity)")
      ->check(CLI::IsMember({"identity", "murmurhash3_x86_128"}));
  app.add_option("--compress", compress,
                 "gzip | none: shard data and minishard indices, Zarr chunks (gzip); unsharded precomputed\n"
                 "chunks are always raw, as the format defines")
      ->check(CLI::IsMember({"gzip", "none"}));
  app.add_option("--gzip-level", opt.gzip_level, "1..9 (1)")->check(CLI::Range(1, 9));
  app.add_option("--memory", memory, "memory budget for decoded bricks in flight (default: 1GiB)");
  app.add_option("--threads", opt.threads, "bricks decoded at once (default: all cores)");
  app.add_flag("--force", force, "replace an existing DIR (swapped atomically, then the old tree removed)");
  app.add_flag("-q,--quiet", quiet, "no progress");
  app.add_flag("--json", json, "print the result as one JSON object on stdout");
  app.set_version_flag("--version", version_string());
  if (auto stop = parse_command_line(app, argc, argv)) return *stop;
  auto fail = [](const brickfmt::Status& s) { return report_failure("brick-export", s); };
  if (output.empty()) return fail(brickfmt::invalid_argument("name the output directory (DIR or -o DIR)"));
  opt.format = to == "precomputed" ? ExportOptions::Format::kPrecomputed : ExportOptions::Format::kOmeZarr;
  if (opt.format == ExportOptions::Format::kOmeZarr && opt.sharded) {
    return fail(brickfmt::invalid_argument("--sharded is for --to precomputed"));
  }
  opt.hash = hash == "identity" ? brickserve::ShardHash::kIdentity : brickserve::ShardHash::kMurmurHash3X86_128;
  if (compress == "none") opt.gzip_level = 0;
  const auto budget = parse_size(memory.empty() ? "1GiB" : memory);
  if (!budget) return fail(brickfmt::invalid_argument("--memory: not a size: '" + memory + "'"));

  auto reader = brickfmt::Reader::open(path);
  if (!reader) return fail(reader.status());
  const std::uint64_t per_brick = bytes_per_brick_in_flight(*reader);
  if (opt.threads == 0) opt.threads = std::max(1u, std::thread::hardware_concurrency());
  const std::uint64_t fit = *budget / per_brick;
  if (fit == 0) {
    return fail(brickfmt::out_of_memory("--memory " + format_bytes(*budget) + " cannot hold one brick in flight (" +
                                        format_bytes(per_brick) + ")"));
  }
  opt.threads = static_cast<unsigned>(std::min<std::uint64_t>(opt.threads, fit));

  install_interrupt_handler();
  ProgressLine progress(!quiet && !json);
  opt.progress = [&](double f, std::uint64_t bytes) {
    progress.update(f, bytes, "");
    return !interrupted();
  };
  // No caching across bricks: each chunk is one brick, read once.
  brickfmt::BrickCache cache(*reader, 0, brickfmt::CachePolicy::kLru);
  auto out = AtomicDirectory::create(output, force);
  if (!out) return fail(out.status());
  std::string name = std::filesystem::path(path).stem().string();
  ExportSummary summary;
  if (auto s = export_tree(cache, name, opt, *out, &summary); !s) {
    progress.finish();
    return fail(s);
  }
  if (auto s = out->commit(); !s) return fail(s);
  progress.finish();
  if (json) {
    nlohmann::json j = {{"file", path},
                        {"output", output},
                        {"format", to},
                        {"sharded", opt.sharded},
                        {"files", summary.files},
                        {"bytes", summary.bytes},
                        {"chunks", summary.chunks},
                        {"warnings", summary.warnings}};
    if (opt.sharded) j["sharding"] = summary.sharding;
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else {
    for (const auto& w : summary.warnings) std::fprintf(stderr, "brick-export: note: %s\n", w.c_str());
    if (!quiet) {
      std::fprintf(stderr, "wrote %s (%s%s): %llu chunks in %llu files, %s\n", output.c_str(), to.c_str(),
                   opt.sharded ? ", sharded" : "", (unsigned long long)summary.chunks,
                   (unsigned long long)summary.files, format_bytes(summary.bytes).c_str());
    }
  }
  return kExitOk;
}
