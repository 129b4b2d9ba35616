// brick-capture: runs an unmodified program with libbrick_capture.so preloaded, after
// checking that preloading can work for it (statically linked, 32-bit and set-user-ID
// programs are reported, not run) and that the capture's configuration is valid.
//   brick-capture --capture 'pattern=out_*.raw;dims=256,256,256;type=f32' -- ./sim args
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "brickfmt/stream.h"
#include "capture_config.hpp"
#include "elf_check.hpp"

namespace {

constexpr const char* kUsage =
    "usage: brick-capture [--capture SPEC] [--library PATH] [--check] [--quiet] -- PROGRAM [ARGS...]\n"
    "\n"
    "Runs PROGRAM with libbrick_capture.so preloaded (LD_PRELOAD), so that the files it writes whose names\n"
    "match SPEC's pattern are converted to .brick files as they are written. SPEC (or $BRICK_CAPTURE):\n"
    "  pattern=GLOB;dims=X,Y,Z;type=T   required: which files, and the volume each holds\n"
    "  components=N offset=BYTES spacing=X,Y,Z origin=X,Y,Z     the rest of the raw layout\n"
    "  passthrough=0|1   also write the raw file (1, default) or only the .brick (0)\n"
    "  dir=DIR series=FILE log=FILE reorder=SIZE verbose=0|1\n"
    "  brick= ghost= codec= shuffle= quantize= layout= seed= filter= sub-brick-stats= memory= threads= queue=\n"
    "        as brick-convert's options (threads=1 by default: one helper thread)\n"
    "--check     report whether PROGRAM can be captured, and exit (0 yes, 5 no)\n"
    "--library   the interposer (default: beside this program, or in the installed library directory)\n"
    "Exit codes: PROGRAM's own once it runs; 2 usage or an invalid SPEC, 3 PROGRAM or the library not\n"
    "found, 5 PROGRAM cannot be interposed (statically linked, 32-bit, set-user-ID).\n";

std::string default_library() {
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe");
  for (const auto& candidate :
       {self.parent_path() / "libbrick_capture.so", self.parent_path().parent_path() / "lib" / "libbrick_capture.so",
        self.parent_path().parent_path() / "lib64" / "libbrick_capture.so"}) {
    if (std::filesystem::exists(candidate)) return candidate.string();
  }
  return {};
}

int usage(const std::string& message) {
  std::fprintf(stderr, "brick-capture: error: %s\n%s", message.c_str(), kUsage);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string spec = std::getenv("BRICK_CAPTURE") ? std::getenv("BRICK_CAPTURE") : "";
  std::string library;
  bool check = false, quiet = false;
  int i = 1;
  for (; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") {
      ++i;
      break;
    }
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a == "--version") {
      std::printf("brick-capture (brickfmt %s)\n", brickfmt_stream_library_version());
      return 0;
    }
    if (a == "--check") {
      check = true;
    } else if (a == "--quiet" || a == "-q") {
      quiet = true;
    } else if ((a == "--capture" || a == "--library") && i + 1 < argc) {
      (a == "--capture" ? spec : library) = argv[++i];
    } else if (a.rfind("--", 0) == 0) {
      return usage("unknown option " + a);
    } else {
      break;  // the program, without "--"
    }
  }
  if (i >= argc) return usage("no PROGRAM to run");
  const brickcapture::ElfReport elf = brickcapture::check_program(argv[i]);
  if (check) {
    std::printf("%s\n", elf.reason.c_str());
    if (!elf.imports.empty()) {
      std::string list;
      for (const auto& s : elf.imports) list += (list.empty() ? "" : ", ") + s;
      std::printf("imports: %s%s\n", list.c_str(),
                  elf.imports_syscall ? " (and syscall: writes made by raw system calls are not seen)" : "");
    }
    return elf.interposable ? 0 : 5;
  }
  if (!elf.interposable) {
    std::fprintf(stderr, "brick-capture: error: %s\n", elf.reason.c_str());
    return elf.reason.find("cannot be read") != std::string::npos ? 3 : 5;
  }
  if (spec.empty()) return usage("no capture: give --capture SPEC or set BRICK_CAPTURE");
  auto config = brickcapture::parse_capture_config(spec);
  if (!config) return usage(config.status().message());
  if (library.empty()) library = default_library();
  if (library.empty() || ::access(library.c_str(), R_OK) != 0) {
    std::fprintf(stderr, "brick-capture: error: libbrick_capture.so not found%s; give --library PATH\n",
                 library.empty() ? "" : (" at " + library).c_str());
    return 3;
  }
  const char* preload = std::getenv("LD_PRELOAD");
  const std::string joined = library + (preload && *preload ? std::string(":") + preload : std::string());
  ::setenv("LD_PRELOAD", joined.c_str(), 1);
  ::setenv("BRICK_CAPTURE", spec.c_str(), 1);
  // exec keeps the process id: the interposer knows the program it was launched for, and
  // says at its exit if that program opened no matching file at all.
  ::setenv("BRICK_CAPTURE_PROGRAM_PID", std::to_string(::getpid()).c_str(), 1);
  if (!quiet && config->verbose) std::fprintf(stderr, "brick-capture: %s\n", elf.reason.c_str());
  ::execvp(argv[i], argv + i);
  std::fprintf(stderr, "brick-capture: error: cannot run %s: %s\n", argv[i], std::strerror(errno));
  return 3;
}
