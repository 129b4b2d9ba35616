#include "elf_check.hpp"

#include <elf.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace brickcapture {
namespace {

constexpr std::array<const char*, 24> kInterposed = {
    "open",   "open64",  "openat",  "openat64", "__open_2", "__open64_2", "creat",   "creat64",
    "fopen",  "fopen64", "fdopen",  "write",    "pwrite",   "pwrite64",   "writev",  "pwritev",
    "fwrite", "fputs",   "fprintf", "close",    "fclose",   "lseek",      "lseek64", "ftruncate"};

std::string find_in_path(const std::string& name) {
  if (name.find('/') != std::string::npos) return name;
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/local/bin:/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string candidate = (dir.empty() ? std::string(".") : dir) + "/" + name;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return name;
}

bool read_at(std::ifstream& in, std::uint64_t offset, void* out, std::size_t bytes) {
  in.seekg(static_cast<std::streamoff>(offset));
  in.read(static_cast<char*>(out), static_cast<std::streamsize>(bytes));
  return static_cast<std::size_t>(in.gcount()) == bytes;
}

// The undefined function symbols of .dynsym, by name (bounded: a hostile file cannot make
// this read more than its own size, nor more than 16 MiB of names).
void dynamic_imports(std::ifstream& in, const Elf64_Ehdr& eh, std::uint64_t file_size, ElfReport* r) {
  if (eh.e_shentsize != sizeof(Elf64_Shdr) || eh.e_shnum == 0 || eh.e_shnum > 4096) return;
  std::vector<Elf64_Shdr> sections(eh.e_shnum);
  if (eh.e_shoff > file_size || !read_at(in, eh.e_shoff, sections.data(), sections.size() * sizeof(Elf64_Shdr))) {
    return;
  }
  for (const Elf64_Shdr& s : sections) {
    if (s.sh_type != SHT_DYNSYM || s.sh_link >= sections.size() || s.sh_entsize != sizeof(Elf64_Sym)) continue;
    const Elf64_Shdr& strtab = sections[s.sh_link];
    if (s.sh_offset > file_size || s.sh_size > file_size - s.sh_offset || strtab.sh_offset > file_size ||
        strtab.sh_size > file_size - strtab.sh_offset || strtab.sh_size > (16u << 20)) {
      return;
    }
    std::vector<Elf64_Sym> syms(s.sh_size / sizeof(Elf64_Sym));
    std::string names(strtab.sh_size, '\0');
    if (!read_at(in, s.sh_offset, syms.data(), syms.size() * sizeof(Elf64_Sym)) ||
        !read_at(in, strtab.sh_offset, names.data(), names.size())) {
      return;
    }
    for (const Elf64_Sym& sym : syms) {
      if (sym.st_shndx != SHN_UNDEF || sym.st_name >= names.size()) continue;
      const char* name = names.c_str() + sym.st_name;
      if (std::strcmp(name, "syscall") == 0) r->imports_syscall = true;
      for (const char* want : kInterposed)
        if (std::strcmp(name, want) == 0) r->imports.emplace_back(name);
    }
  }
  std::sort(r->imports.begin(), r->imports.end());
  r->imports.erase(std::unique(r->imports.begin(), r->imports.end()), r->imports.end());
}

ElfReport check_file(const std::string& path, int depth) {
  ElfReport r;
  r.program = path;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    r.reason = path + ": cannot be read";
    return r;
  }
  char head[256] = {};
  in.read(head, sizeof head);
  const std::size_t got = static_cast<std::size_t>(in.gcount());
  in.clear();
  if (got >= 2 && head[0] == '#' && head[1] == '!' && depth == 0) {
    // A script: what runs is its interpreter (and whatever it starts inherits LD_PRELOAD).
    std::string line(head + 2, got - 2);
    line = line.substr(0, line.find('\n'));
    std::istringstream words(line);
    std::string interpreter, first_arg;
    words >> interpreter >> first_arg;
    if (interpreter.ends_with("/env") && !first_arg.empty()) interpreter = find_in_path(first_arg);
    ElfReport inner = check_file(interpreter, 1);
    inner.reason = "a script run by " + interpreter + ": " + inner.reason;
    return inner;
  }
  if (got < sizeof(Elf64_Ehdr) || std::memcmp(head, ELFMAG, SELFMAG) != 0) {
    r.reason = path + " is not an ELF program";
    return r;
  }
  if (head[EI_CLASS] != ELFCLASS64) {
    r.reason = path + " is a 32-bit program; libbrick_capture.so is 64-bit and cannot be loaded into it";
    return r;
  }
  Elf64_Ehdr eh;
  std::memcpy(&eh, head, sizeof eh);
  struct stat st {};
  ::stat(path.c_str(), &st);
  const std::uint64_t size = static_cast<std::uint64_t>(st.st_size);
  bool interp = false, dynamic = false;
  if (eh.e_phentsize == sizeof(Elf64_Phdr) && eh.e_phnum > 0 && eh.e_phnum < 4096 && eh.e_phoff < size) {
    std::vector<Elf64_Phdr> ph(eh.e_phnum);
    if (read_at(in, eh.e_phoff, ph.data(), ph.size() * sizeof(Elf64_Phdr))) {
      for (const Elf64_Phdr& p : ph) {
        interp |= p.p_type == PT_INTERP;
        dynamic |= p.p_type == PT_DYNAMIC;
      }
    }
  }
  dynamic_imports(in, eh, size, &r);
  if (!interp) {
    r.reason = path + " is statically linked" + (dynamic ? std::string(" (static-pie)") : std::string()) +
               ": it has no dynamic loader (no PT_INTERP), so LD_PRELOAD cannot put the capture in front of its "
               "writes. Link it dynamically, or write through the stream API (brickfmt/stream.h)";
    return r;
  }
  if ((st.st_mode & (S_ISUID | S_ISGID)) && (st.st_uid != ::getuid() || st.st_gid != ::getgid())) {
    r.reason = path + " is set-user-ID or set-group-ID: the dynamic loader ignores LD_PRELOAD for it";
    return r;
  }
  r.interposable = true;
  r.reason = path + " is dynamically linked: its writes through the C library can be captured";
  return r;
}

}  // namespace

ElfReport check_program(const std::string& program) { return check_file(find_in_path(program), 0); }

}  // namespace brickcapture
