// The shape every tool's main() has, in one place: describe the command line
// into a plain options value, parse argv (help, version and usage errors mapped
// to exit codes), then hand the value to the tool's run step, which resolves it
// (checks and types every option) and does the work.
//
//   int main(int argc, char** argv) {
//     return brickcli::tool_main<RebrickArgs>(argc, argv, kAbout, kFooter, add_rebrick_options, run_rebrick);
//   }
#pragma once

#include <malloc.h>

#include <CLI/CLI.hpp>
#include <string>

#include "cli_common.hpp"
#include "cli_parse.hpp"

namespace brickcli {

// `about`: the one-line description --help starts with; `footer`: examples and
// notes, to which the exit codes are appended. `describe(app, args)` declares
// the options into `args`; `run(args)` returns the exit code.
template <class Args, class Describe, class Run>
int tool_main(int argc, char** argv, const std::string& about, const std::string& footer, Describe&& describe,
              Run&& run) {
  // Large buffers (bricks, slabs, images) straight from mmap, so that freeing them
  // returns the memory to the system and a budget measures what is really held.
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  CLI::App app{about};
  app.footer(footer + kExitCodeHelp);
  Args args;
  describe(app, args);
  if (auto stop = parse_command_line(app, argc, argv)) return *stop;
  return run(args);
}

}  // namespace brickcli
