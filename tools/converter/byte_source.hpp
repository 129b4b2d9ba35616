// The byte-source seam every importer reads through, in the spirit of
// OpenImageIO's IOProxy: a ByteSource is pread-style read-only bytes (a file
// on disk, or bytes in memory), and InputFiles is a set of named sources (the
// filesystem, or named in-memory files) for the formats that span several
// files: detached headers (.nhdr, .mhd, .hdr/.img), image stacks, DICOM
// series. A fuzzer, a test or a future remote store hands an importer its
// bytes through these; no importer opens a file any other way, except that a
// third-party library that insists on a path (HDF5, NetCDF-C, OpenImageIO) is
// given the path of a source that is a disk file, and the library's own
// memory reader (HDF5 file images, nc_open_mem, an OpenImageIO IOProxy)
// otherwise.
//
//   auto files = std::make_shared<brickconv::MemoryFiles>();
//   files->add("ct.nhdr", header_bytes);
//   files->add("ct.raw", voxel_bytes);  // the header's "data file: ct.raw", beside it
//   auto input = brickconv::open_volume(files, "ct.nhdr", "", {});
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "brickfmt/status.hpp"

namespace brickconv {

// Read-only bytes with a size taken once, read by position. Reads are safe
// from several threads at once (both implementations here are).
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  // For messages: the path, or the in-memory file's name.
  virtual const std::string& name() const = 0;
  virtual std::uint64_t size() const = 0;
  // Up to out.size() bytes at `offset`; 0 only at the end. Errors: kIo.
  virtual brickfmt::Result<std::size_t> read_some(std::uint64_t offset, std::span<std::byte> out) const = 0;
  // The whole contents when they are held in memory (for libraries that read
  // from memory), else nullopt.
  virtual std::optional<std::span<const std::byte>> in_memory() const { return std::nullopt; }
  // The path when the bytes are a file of this process's filesystem (for
  // libraries that insist on a path), else nullptr.
  virtual const std::string* disk_path() const { return nullptr; }

  // Exactly out.size() bytes at `offset`. Errors: kIo, kCorrupt ("'name' ends
  // at byte N; data continue to byte M").
  brickfmt::Status read_exact(std::uint64_t offset, std::span<std::byte> out) const;
};

// A disk file, opened now. Errors: kIo (missing, unreadable, a directory).
brickfmt::Result<std::unique_ptr<ByteSource>> open_file_source(const std::string& path);
// Bytes in memory, shared (not copied) between the sources made from them.
std::unique_ptr<ByteSource> make_memory_source(std::shared_ptr<const std::vector<std::byte>> bytes, std::string name);

// The first `max_bytes` of a source (fewer at its end), as text.
brickfmt::Result<std::string> read_head(const ByteSource& source, std::size_t max_bytes);
// A source's whole contents: a view of them when they are in memory, else
// read into `holder` (at most `max_bytes`; kUnsupported beyond).
brickfmt::Result<std::span<const std::byte>> whole_contents(const ByteSource& source, std::vector<std::byte>& holder,
                                                            std::uint64_t max_bytes);

enum class EntryKind { kMissing, kFile, kDirectory, kOther };

// Named sources. Names are paths ('/'-separated); a file named in a header is
// looked up beside the header (importer_common's resolve_beside).
class InputFiles {
 public:
  virtual ~InputFiles() = default;
  // Errors: kIo (no such file, unreadable, a directory).
  virtual brickfmt::Result<std::unique_ptr<ByteSource>> open(const std::string& name) const = 0;
  virtual EntryKind kind(const std::string& name) const = 0;
  // The regular files in directory `dir` (and below it when `recursive`), as
  // names open() takes, sorted; at most `max_files` + 1 of them (more tell
  // the caller there are too many). Errors: kIo (cannot list).
  virtual brickfmt::Result<std::vector<std::string>> list(const std::string& dir, bool recursive,
                                                          std::size_t max_files) const = 0;
  // The regular files matching a shell pattern (* ? [...]; '/' matched only
  // by '/'), sorted; at most `max_files` + 1.
  virtual std::vector<std::string> glob(const std::string& pattern, std::size_t max_files) const = 0;
};

// Importers keep their InputFiles for as long as they read (detached data,
// one file per slice), so they share them.
using FilesPtr = std::shared_ptr<const InputFiles>;

// The process's filesystem.
FilesPtr disk_files();

// Named in-memory files; a directory is any name prefix ending in '/'.
//   MemoryFiles f; f.add("series/a.dcm", a); f.add("series/b.dcm", b);  // "series" is a directory
class MemoryFiles final : public InputFiles {
 public:
  // Adds (or replaces) a file. Names are normalised ("./a//b" is "a/b").
  void add(const std::string& name, std::vector<std::byte> bytes);
  void add(const std::string& name, std::span<const std::byte> bytes) {
    add(name, std::vector<std::byte>(bytes.begin(), bytes.end()));
  }

  brickfmt::Result<std::unique_ptr<ByteSource>> open(const std::string& name) const override;
  EntryKind kind(const std::string& name) const override;
  brickfmt::Result<std::vector<std::string>> list(const std::string& dir, bool recursive,
                                                  std::size_t max_files) const override;
  std::vector<std::string> glob(const std::string& pattern, std::size_t max_files) const override;

 private:
  std::map<std::string, std::shared_ptr<const std::vector<std::byte>>> files_;
};

}  // namespace brickconv
