// What LD_PRELOAD can and cannot reach in a program, read from its ELF file before it
// runs: a statically linked program (no PT_INTERP: no dynamic loader, so no preloading —
// static-pie included), a 32-bit one (the 64-bit interposer cannot load into it), a
// set-user-ID one (the loader ignores LD_PRELOAD for it), a script (its interpreter is
// what runs). Also lists the interposed functions it imports, for --check.
#pragma once

#include <string>
#include <vector>

namespace brickcapture {

struct ElfReport {
  bool interposable = false;
  std::string program;               // the file examined (a script's interpreter, resolved)
  std::string reason;                // why not, or how (one sentence)
  std::vector<std::string> imports;  // interposed functions in its dynamic symbol table
  bool imports_syscall = false;      // it may also write by raw system calls, which no interposer sees
};

// `program` as execvp would find it (PATH searched when it has no '/').
ElfReport check_program(const std::string& program);

}  // namespace brickcapture
