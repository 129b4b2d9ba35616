// What the DICOM importer does itself around GDCM's codecs:
//  * RLE Lossless (PS3.5 Annex G) is decoded here: GDCM's RLE codec asserts
//    (aborts the process) on a damaged segment, and the format is small enough
//    to decode with every count checked. One fragment per frame: a 64-byte
//    header (segment count, 15 offsets), then one PackBits segment per byte
//    plane, most significant byte first, sample by sample.
//  * JPEG, JPEG-LS and JPEG 2000 frames are decoded by GDCM, but only after
//    their codestream header (SOF / SOF55 / SIZ) has been checked against the
//    DICOM header: a codestream that declares a larger image than Rows x
//    Columns makes GDCM write past its buffer.
#include <cstring>

#include "dicom_series.hpp"

namespace brickconv::detail {

using brickfmt::Status;

Status decode_rle_frame(std::span<const std::byte> fragment, std::uint32_t samples, std::uint32_t bytes_per_sample,
                        std::uint64_t pixels, std::span<std::byte> out, const std::string& where) {
  const std::uint32_t planes = samples * bytes_per_sample;
  if (out.size() != pixels * planes) return brickfmt::internal_error(where + "RLE output buffer of the wrong size");
  if (fragment.size() < 64)
    return brickfmt::corrupt(where + "RLE fragment of " + std::to_string(fragment.size()) +
                             " bytes is shorter than its 64-byte header");
  auto u32 = [&](std::size_t off) {
    std::uint32_t v;
    std::memcpy(&v, &fragment[off], 4);
    return v;  // RLE headers are little-endian
  };
  const std::uint32_t segments = u32(0);
  if (segments != planes)
    return brickfmt::corrupt(where + "RLE header gives " + std::to_string(segments) + " segments; " +
                             std::to_string(planes) + " are needed (" + std::to_string(samples) + " sample(s) of " +
                             std::to_string(bytes_per_sample) + " byte(s))");
  for (std::uint32_t s = 0; s < segments; ++s) {
    const std::uint64_t begin = u32(4 + 4 * s);
    const std::uint64_t end = s + 1 < segments ? u32(4 + 4 * (s + 1)) : fragment.size();
    if (begin < 64 || begin > end || end > fragment.size())
      return brickfmt::corrupt(where + "RLE segment " + std::to_string(s + 1) + " lies at bytes " +
                               std::to_string(begin) + ".." + std::to_string(end) + " of a " +
                               std::to_string(fragment.size()) + "-byte fragment");
    // Segment s holds byte (bytes_per_sample - 1 - b) of sample `sample`: MSB first.
    const std::uint32_t sample = s / bytes_per_sample, b = bytes_per_sample - 1 - s % bytes_per_sample;
    const std::size_t stride = planes, first = sample * bytes_per_sample + b;
    std::uint64_t i = begin, n = 0;
    while (n < pixels && i < end) {
      const int control = static_cast<std::int8_t>(fragment[i++]);
      if (control >= 0) {
        const std::uint64_t count = static_cast<std::uint64_t>(control) + 1;
        if (i + count > end || n + count > pixels) break;
        for (std::uint64_t k = 0; k < count; ++k) out[(n + k) * stride + first] = fragment[i + k];
        i += count;
        n += count;
      } else if (control != -128) {
        const std::uint64_t count = static_cast<std::uint64_t>(1 - control);
        if (i >= end || n + count > pixels) break;
        for (std::uint64_t k = 0; k < count; ++k) out[(n + k) * stride + first] = fragment[i];
        ++i;
        n += count;
      }
    }
    if (n != pixels)
      return brickfmt::corrupt(where + "RLE segment " + std::to_string(s + 1) + " decodes to " + std::to_string(n) +
                               " bytes, not " + std::to_string(pixels));
  }
  return Status::ok();
}

namespace {

std::uint32_t be16(std::span<const std::byte> b, std::size_t at) {
  return (std::to_integer<std::uint32_t>(b[at]) << 8) | std::to_integer<std::uint32_t>(b[at + 1]);
}
std::uint32_t be32(std::span<const std::byte> b, std::size_t at) { return (be16(b, at) << 16) | be16(b, at + 2); }

struct FrameHeader {
  std::uint64_t columns = 0, rows = 0, components = 0, precision = 0;
};

// JPEG (SOFn) and JPEG-LS (SOF55): every marker segment from SOI to the first
// start of scan must be well-formed (GDCM's JPEG codec asserts on a damaged
// one), and exactly one frame header come before it.
std::optional<FrameHeader> jpeg_frame_header(std::span<const std::byte> b, std::string& why) {
  if (b.size() < 4 || be16(b, 0) != 0xffd8) {
    why = "no JPEG start-of-image marker";
    return std::nullopt;
  }
  std::optional<FrameHeader> frame;
  std::size_t at = 2;
  while (at + 4 <= b.size()) {
    if (std::to_integer<unsigned>(b[at]) != 0xff) {
      why = "the JPEG header is damaged at byte " + std::to_string(at) + " (no marker where one should be)";
      return std::nullopt;
    }
    const std::uint32_t marker = be16(b, at);
    if (marker == 0xffff) {  // fill byte
      ++at;
      continue;
    }
    const std::uint32_t length = be16(b, at + 2);
    if (length < 2 || at + 2 + length > b.size()) break;
    const bool sof =
        (marker >= 0xffc0 && marker <= 0xffcf && marker != 0xffc4 && marker != 0xffc8 && marker != 0xffcc) ||
        marker == 0xfff7;
    if (sof) {
      if (frame || length < 8) {
        why = frame ? "two JPEG frame headers" : "a JPEG frame header too short";
        return std::nullopt;
      }
      frame = FrameHeader{be16(b, at + 7), be16(b, at + 5), std::to_integer<std::uint32_t>(b[at + 9]),
                          std::to_integer<std::uint32_t>(b[at + 4])};
    }
    if (marker == 0xffda) {  // start of scan: the entropy-coded data follow
      if (!frame) why = "a JPEG scan before any frame header (SOF)";
      return frame;
    }
    at += 2 + length;
  }
  why = "no complete JPEG header (SOF and SOS) in the first " + std::to_string(b.size()) + " bytes";
  return std::nullopt;
}

// JPEG 2000: the SIZ segment after SOC (a JP2 wrapper is searched through).
std::optional<FrameHeader> j2k_frame_header(std::span<const std::byte> b, std::string& why) {
  for (std::size_t at = 0; at + 42 <= b.size(); ++at) {
    if (be16(b, at) != 0xff4f || be16(b, at + 2) != 0xff51) continue;
    const std::size_t s = at + 4;  // Lsiz
    const std::uint32_t xsiz = be32(b, s + 4), ysiz = be32(b, s + 8), xo = be32(b, s + 12), yo = be32(b, s + 16);
    const std::uint32_t csiz = be16(b, s + 36);
    if (xo > xsiz || yo > ysiz || csiz == 0 || s + 38 + 3 * std::size_t{csiz} > b.size()) break;
    FrameHeader h{xsiz - xo, ysiz - yo, csiz, 0};
    for (std::uint32_t c = 0; c < csiz; ++c) {
      const std::size_t p = s + 38 + 3 * c;
      const std::uint32_t bits = (std::to_integer<std::uint32_t>(b[p]) & 0x7f) + 1;
      if (std::to_integer<unsigned>(b[p + 1]) != 1 || std::to_integer<unsigned>(b[p + 2]) != 1) {
        why = "JPEG 2000 component " + std::to_string(c) + " is subsampled";
        return std::nullopt;
      }
      h.precision = std::max<std::uint64_t>(h.precision, bits);
    }
    return h;
  }
  why = "no JPEG 2000 SIZ segment in the first " + std::to_string(b.size()) + " bytes";
  return std::nullopt;
}

}  // namespace

Status check_codestream_header(std::span<const std::byte> head, const std::string& transfer_syntax,
                               std::uint32_t columns, std::uint32_t rows, std::uint32_t samples,
                               std::uint32_t bits_allocated, const std::string& where) {
  const bool j2k = transfer_syntax == "1.2.840.10008.1.2.4.90" || transfer_syntax == "1.2.840.10008.1.2.4.91";
  const bool jpeg = transfer_syntax.rfind("1.2.840.10008.1.2.4.", 0) == 0 && !j2k;
  if (!j2k && !jpeg) return Status::ok();  // no codestream header to check (deflate is refused earlier)
  std::string why;
  const auto h = j2k ? j2k_frame_header(head, why) : jpeg_frame_header(head, why);
  if (!h) return brickfmt::corrupt(where + why);
  if (h->columns != columns || h->rows != rows || h->components != samples || h->precision == 0 ||
      h->precision > bits_allocated)
    return brickfmt::corrupt(where + "the compressed frame declares " + std::to_string(h->columns) + "x" +
                             std::to_string(h->rows) + " pixels of " + std::to_string(h->components) + " x " +
                             std::to_string(h->precision) + " bits; the DICOM header says " + std::to_string(columns) +
                             "x" + std::to_string(rows) + " of " + std::to_string(samples) + " x up to " +
                             std::to_string(bits_allocated));
  return Status::ok();
}

}  // namespace brickconv::detail
