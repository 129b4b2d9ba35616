// brick-convert as two steps: parse the command line into a ConvertCommand (a plain
// value: what to read, how to import it, the library's BuildOptions as the user
// described them), then run it. main() is the two calls; the tests parse without running.
//
//   auto parsed = brickconv::parse_convert_command(argc, argv);
//   if (const int* stop = std::get_if<int>(&parsed)) return *stop;    // --help, --version, a usage error
//   return brickconv::run_convert(std::get<brickconv::ConvertCommand>(parsed));
#pragma once

#include <string>
#include <variant>

#include "brickfmt/builder.hpp"
#include "volume_input.hpp"

namespace brickconv {

struct ConvertCommand {
  std::string input;   // the first positional argument (the others are import.more_inputs)
  std::string output;  // the .brick file, written atomically
  std::string format;  // --format, "" = detect
  ImportOptions import;
  // Only what the command line gives; every option it leaves out keeps the library's
  // default (BuildOptions{}), and build_file resolves the rest, so a program linking the
  // library gets what brick-convert does.
  brickfmt::BuildOptions build;
  // The settings as written into the file's converter_settings metadata: the command's
  // own spelling of each option, never a path (paths can identify a patient).
  std::string settings;
  bool keep_phi = false, quiet = false, json = false;
};

// The command, or the exit code to stop with now: 0 after --help or --version; 2 (the
// message printed on stderr) for a command line CLI11 rejects or a bad option value.
std::variant<ConvertCommand, int> parse_convert_command(int argc, char** argv);

// Opens the input, converts it and reports (progress on a terminal, a summary, --json).
// Returns the exit code (brickcli::ExitCode).
int run_convert(const ConvertCommand& command);

}  // namespace brickconv
