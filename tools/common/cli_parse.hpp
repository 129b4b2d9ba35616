// Command-line parsing shared by the tools: CLI11's help, version and errors
// mapped to the tools' exit codes.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>

#include "cli_common.hpp"

namespace brickcli {

// Parses argv; returns the exit code when the tool should stop now (after
// --help or --version: 0; on a bad command line: kExitUsage), else nullopt.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitUsage;
  }
  return std::nullopt;
}

}  // namespace brickcli
