// The index decoder (spec §4, §13.3 H1..X3) on its own, past the checksum: the
// input is a superblock and an index (a .brick file without its payloads); the
// target takes the superblock's minor version, payload offset and file size as
// they are, and makes the index checksum match, so every mutation reaches the
// field checks. A decoded index must encode to bytes that decode to the same index.
#include "codec/checksum.hpp"
#include "format/index_codec.hpp"
#include "fuzz_support.hpp"

namespace {
using brickfmt::detail::Superblock;

template <class T>
T field(const std::uint8_t* data, std::size_t at) {
  T v;
  std::memcpy(&v, data + at, sizeof(T));
  return v;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace brickfmt;
  brickfmt_fuzz::AllocMeter::install();
  if (size < detail::kSuperblockBytes) return 0;
  const std::span<const std::byte> index(reinterpret_cast<const std::byte*>(data) + 64, size - 64);
  Superblock sb;
  sb.version_major = field<std::uint16_t>(data, 8);
  sb.version_minor = field<std::uint16_t>(data, 10);
  sb.index_bytes = index.size();
  sb.index_checksum = detail::checksum64(index);
  sb.payload_offset = field<std::uint64_t>(data, 40);
  sb.file_bytes = field<std::uint64_t>(data, 48);
  brickfmt_fuzz::AllocMeter::start();
  auto decoded = detail::decode_index(index, sb);
  brickfmt_fuzz::AllocMeter::expect_at_most(reader_open_memory_limit(index.size()), "decode_index");
  if (!decoded) {
    brickfmt_fuzz::check_error(decoded.status(), "decode_index");
    return 0;
  }
  // Canonical form: encode (as this library writes: the current minor version, whose
  // index has the section area), decode again, encode again: the same bytes.
  const std::vector<std::byte> once = detail::encode_index(*decoded);
  Superblock sb2 = sb;
  sb2.version_minor = kFormatVersionMinor;
  sb2.index_bytes = once.size();
  sb2.index_checksum = detail::checksum64(once);
  auto again = detail::decode_index(once, sb2);
  if (!again) brickfmt_fuzz::fail("a decoded index re-encodes to bytes it rejects: " + again.status().message());
  if (detail::encode_index(*again) != once) brickfmt_fuzz::fail("encode(decode(encode(index))) differs");
  return 0;
}
