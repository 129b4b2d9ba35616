#include "hdf5_global_heaps.hpp"

#include <algorithm>
#include <cstring>
#include <optional>
#include <vector>

namespace brickconv::detail {

namespace {

constexpr char kSuperblock[] = "\x89HDF\r\n\x1a\n";
constexpr char kCollection[] = "GCOL";
constexpr char kLocalHeap[] = "HEAP";

std::uint64_t little_endian(const std::byte* p, unsigned bytes) {
  std::uint64_t v = 0;
  for (unsigned i = 0; i < bytes; ++i) v |= std::uint64_t(std::to_integer<std::uint8_t>(p[i])) << (8 * i);
  return v;
}

// The superblock's "size of lengths" (2, 4 or 8), or nullopt without a superblock.
brickfmt::Result<std::optional<unsigned>> length_size(const ByteSource& source) {
  for (std::uint64_t at = 0; at + 16 <= source.size(); at = at ? 2 * at : 512) {
    std::byte h[16];
    BRICKFMT_RETURN_IF_ERROR(source.read_exact(at, h));
    if (std::memcmp(h, kSuperblock, 8) != 0) continue;
    const unsigned version = std::to_integer<unsigned>(h[8]);
    const unsigned size = std::to_integer<unsigned>(h[version >= 2 ? 10 : 14]);
    if (size != 2 && size != 4 && size != 8) return std::optional<unsigned>();  // HDF5 refuses the file
    return std::optional<unsigned>(size);
  }
  return std::optional<unsigned>();
}

// One collection at `at`: version 1, then its size, then objects (index, references,
// 4 reserved bytes, size), each padded to 8 bytes; index 0 is the free space, whose
// size counts its own header. What HDF5 1.10's H5HG__cache_heap_deserialize does,
// with the checks it lacks.
brickfmt::Status check_collection(const ByteSource& source, std::uint64_t at, unsigned lengths,
                                  const std::string& where) {
  const std::uint64_t header = 8 + lengths, object_header = 8 + lengths;
  std::byte h[16];
  if (at + header > source.size()) return brickfmt::Status::ok();
  BRICKFMT_RETURN_IF_ERROR(source.read_exact(at, std::span(h).first(header)));
  // HDF5 checks the version only (its reserved bytes are skipped), so neither may we. A chance
  // "GCOL" in a dataset's bytes almost never passes the size check below (a collection
  // inside the file), so it cannot make a valid file corrupt.
  if (std::to_integer<unsigned>(h[4]) != 1) return brickfmt::Status::ok();
  const std::uint64_t size = little_endian(h + 8, lengths);
  if (size > source.size() - at) return brickfmt::Status::ok();  // HDF5 cannot read it whole: an error there
  const auto bad = [&](std::uint64_t object, const std::string& what) {
    return brickfmt::corrupt(where + ": global heap at byte " + std::to_string(at) + ": the object at byte " +
                             std::to_string(object) + " " + what);
  };
  const std::uint64_t end = at + size;
  for (std::uint64_t p = at + header; p < end;) {
    if (p + object_header > end) break;  // too small for an object: free space
    BRICKFMT_RETURN_IF_ERROR(source.read_exact(p, std::span(h).first(object_header)));
    const std::uint64_t index = little_endian(h, 2), bytes = little_endian(h + 8, lengths);
    if (bytes > end - p) return bad(p, "has " + std::to_string(bytes) + " bytes, past the collection's end");
    const std::uint64_t need = index > 0 ? object_header + (bytes + 7) / 8 * 8 : bytes;
    if (need == 0) return bad(p, "is free space of 0 bytes (HDF5 would read it forever)");
    if (need > end - p) return bad(p, "runs past the collection's end");
    p += need;
  }
  return brickfmt::Status::ok();
}

// A local heap's prefix at `at`: version 0, 3 reserved bytes, then the size of its data
// segment, which HDF5 1.10 allocates as told (a damaged file may say any size).
brickfmt::Status check_local_heap(const ByteSource& source, std::uint64_t at, unsigned lengths,
                                  const std::string& where) {
  std::byte h[32];
  if (at + 8 + 2 * lengths + 8 > source.size()) return brickfmt::Status::ok();
  BRICKFMT_RETURN_IF_ERROR(source.read_exact(at, std::span(h).first(8 + 2 * lengths + 8)));
  if (std::to_integer<unsigned>(h[4]) != 0) return brickfmt::Status::ok();  // HDF5 checks only this
  const std::uint64_t data = little_endian(h + 8, lengths);
  // The prefix ends with the data segment's address (8 bytes here: HDF5 files written with
  // other offset sizes are rare, and a wrong guess only skips the check). A heap whose
  // address lies inside the file but whose size does not fit is what HDF5 would allocate;
  // a chance "HEAP" in a dataset's bytes has a random address, almost never inside the file,
  // so it cannot make a valid file corrupt.
  const std::uint64_t address = little_endian(h + 8 + 2 * lengths, 8);
  if (address < source.size() && data > source.size())
    return brickfmt::corrupt(where + ": local heap at byte " + std::to_string(at) + " claims " + std::to_string(data) +
                             " bytes of data in a file of " + std::to_string(source.size()));
  return brickfmt::Status::ok();
}

// Every occurrence of the 4-byte `signature` that starts in window[0, limit), at file
// offset `start` + its position, checked by `check`.
template <class Check>
brickfmt::Status for_each_signature(std::span<const std::byte> window, std::size_t limit, std::uint64_t start,
                                    const char* signature, Check check) {
  const auto* sig = reinterpret_cast<const std::byte*>(signature);
  for (auto it = window.begin(); (it = std::search(it, window.end(), sig, sig + 4)) != window.end() &&
                                 static_cast<std::size_t>(it - window.begin()) < limit;
       ++it) {
    BRICKFMT_RETURN_IF_ERROR(check(start + static_cast<std::uint64_t>(it - window.begin())));
  }
  return brickfmt::Status::ok();
}

}  // namespace

brickfmt::Status check_global_heaps(const ByteSource& source, const std::string& where) {
  // A file on disk larger than kMaxScannedFile is not scanned: the scan reads every byte
  // once more, which a real multi-gigabyte file should not pay for a damage that only
  // hostile or broken files have (HDF5 then reads them unchecked, as any HDF5 tool does).
  constexpr std::uint64_t kMaxScannedFile = std::uint64_t{1} << 30;
  if (!source.in_memory() && source.size() > kMaxScannedFile) return brickfmt::Status::ok();
  BRICKFMT_ASSIGN_OR_RETURN(std::optional<unsigned> lengths, length_size(source));
  if (!lengths) return brickfmt::Status::ok();
  constexpr std::size_t kBlock = 1 << 20, kOverlap = sizeof(kCollection) - 2;  // a signature across blocks
  std::vector<std::byte> block;
  std::span<const std::byte> bytes;
  if (auto m = source.in_memory()) {
    bytes = *m;
  } else {
    block.resize(kBlock + kOverlap);
  }
  for (std::uint64_t start = 0; start < source.size(); start += kBlock) {
    std::span<const std::byte> window;
    if (!block.empty()) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(block.size(), source.size() - start));
      BRICKFMT_RETURN_IF_ERROR(source.read_exact(start, std::span(block).first(n)));
      window = std::span<const std::byte>(block).first(n);
    } else {
      window = bytes.subspan(start, std::min<std::uint64_t>(kBlock + kOverlap, source.size() - start));
    }
    BRICKFMT_RETURN_IF_ERROR(for_each_signature(window, kBlock, start, kCollection, [&](std::uint64_t at) {
      return check_collection(source, at, *lengths, where);
    }));
    BRICKFMT_RETURN_IF_ERROR(for_each_signature(window, kBlock, start, kLocalHeap, [&](std::uint64_t at) {
      return check_local_heap(source, at, *lengths, where);
    }));
  }
  return brickfmt::Status::ok();
}

}  // namespace brickconv::detail
