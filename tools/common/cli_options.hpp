// The options every tool spells alike, declared in one place so that their
// names, help and parsing agree: --memory, --threads, -q/--quiet, --json and
// --version. Each tool says in its own words what quiet and json mean for it.
//
//   brickcli::CommonOptions common;
//   brickcli::add_common_options(app, common, {.quiet = "no progress line"});
//   ...parse...
//   BRICKFMT_ASSIGN_OR_RETURN(auto bytes, brickcli::parse_size_option("--pool", pool_text));
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "brickfmt/status.hpp"

namespace brickcli {

struct CommonOptions {
  std::string memory;    // --memory as given; "" when not given (or the tool has none)
  unsigned threads = 0;  // 0: all cores
  bool quiet = false;
  bool json = false;
};

struct CommonHelp {
  const char* memory = nullptr;  // nullptr: the tool has no --memory
  const char* threads = "worker threads (default: all cores)";
  const char* quiet = "no progress or summary";
  const char* json = "print the result as one JSON object";
};

// Adds --memory (where help.memory is given), --threads, -q/--quiet, --json and --version.
void add_common_options(CLI::App& app, CommonOptions& options, const CommonHelp& help);

// `text` as a nonzero size ("512MiB", "2GiB", "4096"). Errors: kInvalidArgument
// "OPTION must be a size like 512MiB, got 'TEXT'".
brickfmt::Result<std::uint64_t> parse_size_option(const std::string& option, const std::string& text);

// One JSON document on stdout, then a newline. Text that is not UTF-8 (file
// names are bytes) is replaced rather than thrown on. indent < 0: one line.
void print_json(const nlohmann::json& j, int indent = 2);

}  // namespace brickcli
