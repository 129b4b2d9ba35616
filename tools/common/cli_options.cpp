#include "cli_options.hpp"

#include <iostream>

#include "cli_common.hpp"

namespace brickcli {

void add_common_options(CLI::App& app, CommonOptions& options, const CommonHelp& help) {
  if (help.memory) app.add_option("--memory", options.memory, help.memory);
  app.add_option("--threads", options.threads, help.threads);
  app.add_flag("-q,--quiet", options.quiet, help.quiet);
  app.add_flag("--json", options.json, help.json);
  app.set_version_flag("--version", version_string());
}

brickfmt::Result<std::uint64_t> parse_size_option(const std::string& option, const std::string& text) {
  const auto bytes = parse_size(text);
  if (!bytes || *bytes == 0)
    return brickfmt::invalid_argument(option + " must be a size like 512MiB, got '" + text + "'");
  return *bytes;
}

void print_json(const nlohmann::json& j, int indent) {
  std::cout << j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
}

}  // namespace brickcli
