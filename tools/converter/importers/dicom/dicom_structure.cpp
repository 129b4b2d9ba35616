// A structural check of a DICOM Part 10 file, done before GDCM sees it: GDCM
// as packaged keeps its assert()s and aborts the process on many truncated or
// garbled files (a fuzz run of 700 damaged copies of one file aborted 180
// times). This walk visits every element, sequence, item and encapsulated
// fragment, bounds-checks every length against its container and the file,
// and locates Pixel Data; GDCM then reads only files that passed.
#include <gdcmDicts.h>
#include <gdcmGlobal.h>
#include <gdcmVR.h>

#include <algorithm>
#include <cstring>
#include <string_view>

#include "dicom_series.hpp"
#include "importer_common.hpp"

namespace brickconv::detail {

using brickfmt::Result;
using brickfmt::Status;

namespace {

constexpr std::uint32_t kUndefined = 0xffffffffu;
constexpr int kMaxDepth = 24;
constexpr std::uint64_t kMaxElements = std::uint64_t{1} << 22;

constexpr std::string_view kKnownVRs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FD", "FL", "IS", "LO", "LT",
                                          "OB", "OD", "OF", "OL", "OV", "OW", "PN", "SH", "SL", "SQ", "SS", "ST",
                                          "SV", "TM", "UC", "UI", "UL", "UN", "UR", "US", "UT", "UV"};
// VRs with a 2-byte reserved field and a 4-byte length (PS3.5 7.1.2).
constexpr std::string_view kLongVRs[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ", "SV", "UC", "UN", "UR", "UT", "UV"};

bool in(std::string_view v, std::span<const std::string_view> set) {
  return std::find(set.begin(), set.end(), v) != set.end();
}

std::string hex_tag(std::uint16_t g, std::uint16_t e) {
  static const char* d = "0123456789abcdef";
  std::string s = "(0000,0000)";
  for (int i = 0; i < 4; ++i) {
    s[1 + i] = d[(g >> (12 - 4 * i)) & 15];
    s[6 + i] = d[(e >> (12 - 4 * i)) & 15];
  }
  return s;
}

// Small reads through a 64 KiB window of the file.
class Cursor {
 public:
  explicit Cursor(const ByteSource& f) : f_(f) {}
  std::uint64_t size() const { return f_.size(); }
  Status get(std::uint64_t off, std::size_t n, std::byte* out) {
    if (off + n > f_.size()) return brickfmt::corrupt("ends at byte " + std::to_string(f_.size()));
    if (off < start_ || off + n > start_ + buf_.size()) {
      start_ = off;
      buf_.resize(static_cast<std::size_t>(std::min<std::uint64_t>(64 << 10, f_.size() - off)));
      BRICKFMT_RETURN_IF_ERROR(f_.read_exact(off, buf_));
    }
    std::memcpy(out, &buf_[off - start_], n);
    return Status::ok();
  }

 private:
  const ByteSource& f_;
  std::vector<std::byte> buf_;
  std::uint64_t start_ = 0;
};

struct Encoding {
  bool explicit_vr = true;
  bool big_endian = false;
};

class Walker {
 public:
  Walker(const ByteSource& f, DicomIdentity* seen) : cur_(f), where_("'" + f.name() + "': "), seen_(seen) {}

  Result<DicomLayout> run() {
    DicomLayout out;
    std::byte magic[4];
    if (cur_.size() < 132 || !cur_.get(128, 4, magic).is_ok() || std::memcmp(magic, "DICM", 4) != 0)
      return brickfmt::corrupt(where_ + "not a DICOM Part 10 file (no 'DICM' at byte 128)");
    BRICKFMT_ASSIGN_OR_RETURN(std::uint64_t pos, walk_meta(132, out));
    const std::string& ts = out.transfer_syntax;
    if (ts == "1.2.840.10008.1.2.1.99")
      return brickfmt::unsupported(where_ +
                                   "the Deflated Explicit VR Little Endian transfer syntax is not read "
                                   "(convert with: gdcmconv --raw)");
    const Encoding enc{ts != "1.2.840.10008.1.2", ts == "1.2.840.10008.1.2.2"};
    BRICKFMT_ASSIGN_OR_RETURN(std::uint64_t end, walk_elements(pos, cur_.size(), false, enc, 0, &out));
    (void)end;
    return out;
  }

 private:
  Status fail(std::uint64_t at, const std::string& what) {
    return brickfmt::corrupt(where_ + "malformed at byte " + std::to_string(at) + ": " + what);
  }

  std::uint16_t u16(const std::byte* p, bool be) const {
    std::uint16_t v;
    std::memcpy(&v, p, 2);
    return be ? __builtin_bswap16(v) : v;
  }
  std::uint32_t u32(const std::byte* p, bool be) const {
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    return be ? __builtin_bswap32(v) : v;
  }

  // Group 0002, always explicit VR little endian; its group length must match.
  Result<std::uint64_t> walk_meta(std::uint64_t pos, DicomLayout& out) {
    std::optional<std::uint64_t> declared_end;
    while (true) {
      std::byte h[12];
      if (pos + 8 > cur_.size()) return fail(pos, "the file ends in the File Meta Information");
      BRICKFMT_RETURN_IF_ERROR(cur_.get(pos, 8, h));
      const std::uint16_t g = u16(h, false), e = u16(h + 2, false);
      if (g != 0x0002) break;
      const std::string_view vr(reinterpret_cast<const char*>(h + 4), 2);
      if (!in(vr, kKnownVRs)) return fail(pos, "File Meta element " + hex_tag(g, e) + " has no valid VR");
      // No File Meta element is a sequence (PS3.10 Table 7.1-1), and GDCM asserts on one.
      if (vr == "SQ") return fail(pos, "File Meta element " + hex_tag(g, e) + " is a sequence");
      std::uint64_t header = 8, length = u16(h + 6, false);
      if (in(vr, kLongVRs)) {
        if (pos + 12 > cur_.size()) return fail(pos, "the file ends in the File Meta Information");
        BRICKFMT_RETURN_IF_ERROR(cur_.get(pos, 12, h));
        header = 12;
        length = u32(h + 8, false);
      }
      if (length == kUndefined || pos + header + length > cur_.size())
        return fail(pos, "File Meta element " + hex_tag(g, e) + " runs past the end of the file");
      if (e == 0x0000 && length == 4) {
        std::byte v[4];
        BRICKFMT_RETURN_IF_ERROR(cur_.get(pos + header, 4, v));
        declared_end = pos + header + 4 + u32(v, false);
      }
      if (e == 0x0010 || e == 0x0002) {
        std::string s(static_cast<std::size_t>(std::min<std::uint64_t>(length, 64)), '\0');
        BRICKFMT_RETURN_IF_ERROR(cur_.get(pos + header, s.size(), reinterpret_cast<std::byte*>(s.data())));
        while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
        (e == 0x0010 ? out.transfer_syntax : out.media_storage_sop_class) = s;
        if (e == 0x0002 && seen_) seen_->media_storage_sop_class = s;
      }
      pos += header + length;
      if (pos >= cur_.size()) break;
    }
    if (declared_end && *declared_end != pos)
      return fail(pos, "the File Meta Information Group Length says it ends at byte " + std::to_string(*declared_end));
    if (out.transfer_syntax.empty()) return fail(pos, "no Transfer Syntax UID in the File Meta Information");
    return pos;
  }

  // Elements from `pos` to `end` (a defined-length container), or up to and
  // including an Item Delimitation when `undefined_item`. Returns the end.
  Result<std::uint64_t> walk_elements(std::uint64_t pos, std::uint64_t end, bool undefined_item, Encoding enc,
                                      int depth, DicomLayout* top) {
    if (depth > kMaxDepth) return fail(pos, "sequences nested more than " + std::to_string(kMaxDepth) + " deep");
    while (pos < end) {
      if (++elements_ > kMaxElements) return fail(pos, "more than " + std::to_string(kMaxElements) + " elements");
      if (top) {
        BRICKFMT_ASSIGN_OR_RETURN(const bool padding, zeros_to_end(pos, end));
        if (padding) {
          top->trailing_zero_bytes = end - pos;
          return end;
        }
      }
      std::byte h[12];
      if (pos + 8 > end) return fail(pos, "the data ends inside an element header");
      BRICKFMT_RETURN_IF_ERROR(cur_.get(pos, 8, h));
      const std::uint16_t g = u16(h, enc.big_endian), e = u16(h + 2, enc.big_endian);
      if (g == 0xfffe) {
        if (undefined_item && e == 0xe00d) {
          if (u32(h + 4, enc.big_endian) != 0) return fail(pos, "an Item Delimitation with a non-zero length");
          return pos + 8;
        }
        return fail(pos, "item tag " + hex_tag(g, e) + " outside a sequence");
      }
      std::uint64_t header = 8, length = 0;
      bool sequence = false;
      Encoding inner = enc;
      if (enc.explicit_vr) {
        const std::string_view vr(reinterpret_cast<const char*>(h + 4), 2);
        if (!in(vr, kKnownVRs))
          return fail(pos, "element " + hex_tag(g, e) + " has no valid VR ('" + printable(vr) + "')");
        if (in(vr, kLongVRs)) {
          if (pos + 12 > end) return fail(pos, "the data ends inside an element header");
          BRICKFMT_RETURN_IF_ERROR(cur_.get(pos, 12, h));
          header = 12;
          length = u32(h + 8, enc.big_endian);
        } else {
          length = u16(h + 6, enc.big_endian);
        }
        sequence = vr == "SQ";
        if (vr == "UN" && length == kUndefined) {
          sequence = true;  // an undefined-length UN is a sequence in implicit VR little endian
          inner = Encoding{false, false};
        }
      } else {
        length = u32(h + 4, enc.big_endian);
        sequence = length == kUndefined || is_sequence_tag(g, e);
        if (!sequence && length >= 8 && pos + 16 <= end) {
          // A defined-length private sequence: GDCM parses a value that starts
          // with an item tag as one, so it must be well-formed too.
          std::byte first[4];
          BRICKFMT_RETURN_IF_ERROR(cur_.get(pos + 8, 4, first));
          sequence = u16(first, enc.big_endian) == 0xfffe && u16(first + 2, enc.big_endian) == 0xe000;
        }
      }
      const std::uint64_t value = pos + header;
      if (depth == 0 && g == 0x7fe0 && e == 0x0010 && top) {
        top->has_pixel_data = true;
        top->pixel_value_offset = value;
        if (length == kUndefined) {
          top->encapsulated = true;
          auto frag_end = walk_fragments(value, *top);
          if (!frag_end) return frag_end.status();
          pos = *frag_end;
          continue;
        }
        top->pixel_value_length = length;
        if (value + length > cur_.size()) {
          top->truncated = true;  // reported by the importer if this object is needed
          return cur_.size();
        }
        pos = value + length;
        continue;
      }
      if (sequence) {
        auto seq_end = walk_sequence(value, length, end, inner, depth + 1, g, e);
        if (!seq_end) return seq_end.status();
        pos = *seq_end;
        continue;
      }
      if (length == kUndefined) return fail(pos, "element " + hex_tag(g, e) + " has an undefined length");
      if (value + length > end)
        return fail(pos, "element " + hex_tag(g, e) + " of " + std::to_string(length) + " bytes runs past the end of " +
                             (end == cur_.size() ? std::string("the file") : "its item"));
      if (top && g == 0x0020 && e == 0x000e) BRICKFMT_RETURN_IF_ERROR(note_series_uid(value, length));
      pos = value + length;
    }
    if (undefined_item) return fail(pos, "an item of undefined length has no Item Delimitation");
    return pos;
  }

  Result<std::uint64_t> walk_sequence(std::uint64_t pos, std::uint64_t length, std::uint64_t outer_end, Encoding enc,
                                      int depth, std::uint16_t sg, std::uint16_t se) {
    const bool undefined = length == kUndefined;
    if (!undefined && pos + length > outer_end)
      return fail(pos, "sequence " + hex_tag(sg, se) + " runs past the end of its container");
    const std::uint64_t end = undefined ? outer_end : pos + length;
    while (undefined || pos < end) {
      std::byte h[8];
      if (pos + 8 > end) return fail(pos, "sequence " + hex_tag(sg, se) + " ends inside an item header");
      BRICKFMT_RETURN_IF_ERROR(cur_.get(pos, 8, h));
      const std::uint16_t g = u16(h, enc.big_endian), e = u16(h + 2, enc.big_endian);
      const std::uint32_t len = u32(h + 4, enc.big_endian);
      if (g == 0xfffe && e == 0xe0dd && undefined) {
        if (len != 0) return fail(pos, "a Sequence Delimitation with a non-zero length");
        return pos + 8;
      }
      if (g != 0xfffe || e != 0xe000)
        return fail(pos, "sequence " + hex_tag(sg, se) + " holds " + hex_tag(g, e) + " where an item should be");
      if (len == kUndefined) {
        BRICKFMT_ASSIGN_OR_RETURN(pos, walk_elements(pos + 8, end, true, enc, depth, nullptr));
      } else {
        if (pos + 8 + len > end) return fail(pos, "an item of sequence " + hex_tag(sg, se) + " runs past its end");
        BRICKFMT_ASSIGN_OR_RETURN(pos, walk_elements(pos + 8, pos + 8 + len, false, enc, depth, nullptr));
      }
    }
    return pos;
  }

  // Encapsulated Pixel Data: a Basic Offset Table item, fragments, a delimiter.
  Result<std::uint64_t> walk_fragments(std::uint64_t pos, DicomLayout& out) {
    bool first_item = true;
    while (true) {
      std::byte h[8];
      if (pos + 8 > cur_.size()) {
        out.truncated = true;
        return cur_.size();
      }
      BRICKFMT_RETURN_IF_ERROR(cur_.get(pos, 8, h));
      const std::uint16_t g = u16(h, false), e = u16(h + 2, false);
      const std::uint32_t len = u32(h + 4, false);
      if (g == 0xfffe && e == 0xe0dd) {
        if (len != 0) return fail(pos, "encapsulated Pixel Data ends in a delimiter with a non-zero length");
        return pos + 8;
      }
      if (g != 0xfffe || e != 0xe000 || len == kUndefined)
        return fail(pos, "encapsulated Pixel Data holds " + hex_tag(g, e) + " where a fragment should be");
      if (pos + 8 + len > cur_.size()) {
        out.truncated = true;
        return cur_.size();
      }
      if (!first_item) {
        if (out.fragments.size() >= kMaxDataFiles)
          return fail(pos, "encapsulated Pixel Data of more than " + std::to_string(kMaxDataFiles) + " fragments");
        out.fragments.emplace_back(pos + 8, len);
      }
      first_item = false;  // the Basic Offset Table
      pos += 8 + std::uint64_t{len};
    }
  }

  // Whether every byte from `pos` to `end` is zero: padding after the last
  // element. Asked before every top-level element; the first non-zero byte
  // found is remembered, so that a run of zeros which ends in other bytes (in
  // implicit VR it parses as empty (0000,0000) elements) is scanned once, not
  // once per element.
  Result<bool> zeros_to_end(std::uint64_t pos, std::uint64_t end) {
    if (nonzero_at_ >= pos && nonzero_at_ < end) return false;
    std::byte chunk[4096];
    while (pos < end) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(sizeof chunk, end - pos));
      BRICKFMT_RETURN_IF_ERROR(cur_.get(pos, n, chunk));
      for (std::size_t i = 0; i < n; ++i) {
        if (chunk[i] != std::byte{0}) {
          nonzero_at_ = pos + i;
          return false;
        }
      }
      pos += n;
    }
    return true;
  }

  // Series Instance UID, kept so that a file damaged further on can still be
  // told to belong to a series.
  Status note_series_uid(std::uint64_t value, std::uint64_t length) {
    if (!seen_ || length > 64) return Status::ok();
    std::string s(static_cast<std::size_t>(length), '\0');
    BRICKFMT_RETURN_IF_ERROR(cur_.get(value, s.size(), reinterpret_cast<std::byte*>(s.data())));
    while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
    seen_->series_uid = s;
    return Status::ok();
  }

  static bool is_sequence_tag(std::uint16_t g, std::uint16_t e) {
    // Implicit VR: the dictionary says which public elements are sequences.
    const gdcm::DictEntry& de = gdcm::Global::GetInstance().GetDicts().GetPublicDict().GetDictEntry(gdcm::Tag(g, e));
    return de.GetVR() == gdcm::VR::SQ;
  }

  static std::string printable(std::string_view v) {
    std::string s;
    for (char c : v) s += (c >= 32 && c < 127) ? c : '?';
    return s;
  }

  Cursor cur_;
  std::string where_;
  DicomIdentity* seen_;
  std::uint64_t elements_ = 0;
  std::uint64_t nonzero_at_ = UINT64_MAX;  // a non-zero byte zeros_to_end found (UINT64_MAX: none yet)
};

}  // namespace

Result<DicomLayout> check_dicom_structure(const ByteSource& file, DicomIdentity* seen) {
  return Walker(file, seen).run();
}

}  // namespace brickconv::detail
