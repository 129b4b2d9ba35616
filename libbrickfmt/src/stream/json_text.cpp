#include "stream/json_text.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace brickfmt::detail {
namespace {

class Parser {
 public:
  explicit Parser(std::string_view text) : s_(text) {}

  Result<JsonValue> document() {
    JsonValue v;
    BRICKFMT_RETURN_IF_ERROR(value(&v, 0));
    skip_space();
    if (at_ != s_.size()) return error("the end of the text");
    return v;
  }

 private:
  Status error(const std::string& expected) const {
    return corrupt("JSON: at byte " + std::to_string(at_) + ": expected " + expected);
  }
  void skip_space() {
    while (at_ < s_.size() && (s_[at_] == ' ' || s_[at_] == '\t' || s_[at_] == '\n' || s_[at_] == '\r')) ++at_;
  }
  bool literal(std::string_view word) {
    if (s_.substr(at_, word.size()) != word) return false;
    at_ += word.size();
    return true;
  }

  Status value(JsonValue* v, int depth) {
    if (depth > 64) return error("at most 64 nested arrays and objects");
    skip_space();
    if (at_ >= s_.size()) return error("a value");
    const char c = s_[at_];
    if (c == '{') return object(v, depth);
    if (c == '[') return array(v, depth);
    if (c == '"') {
      v->kind = JsonValue::Kind::kString;
      return string(&v->text);
    }
    if (c == '-' || (c >= '0' && c <= '9')) return number(v);
    if (literal("true") || literal("false")) {
      v->kind = JsonValue::Kind::kBool;
      v->boolean = s_[at_ - 1] == 'e' && s_[at_ - 2] == 'u';  // "true", not "false"
      return Status::ok();
    }
    if (literal("null")) return Status::ok();
    return error("a value");
  }

  Status object(JsonValue* v, int depth) {
    v->kind = JsonValue::Kind::kObject;
    ++at_;  // {
    skip_space();
    if (at_ < s_.size() && s_[at_] == '}') {
      ++at_;
      return Status::ok();
    }
    for (;;) {
      skip_space();
      if (at_ >= s_.size() || s_[at_] != '"') return error("a member name in quotes");
      std::string key;
      BRICKFMT_RETURN_IF_ERROR(string(&key));
      if (v->find(key)) return error("no second member named \"" + key + "\"");
      skip_space();
      if (at_ >= s_.size() || s_[at_] != ':') return error("':'");
      ++at_;
      JsonValue member;
      BRICKFMT_RETURN_IF_ERROR(value(&member, depth + 1));
      v->members.push_back({std::move(key), std::move(member)});
      skip_space();
      if (at_ < s_.size() && s_[at_] == ',') {
        ++at_;
        continue;
      }
      if (at_ < s_.size() && s_[at_] == '}') {
        ++at_;
        return Status::ok();
      }
      return error("',' or '}'");
    }
  }

  Status array(JsonValue* v, int depth) {
    v->kind = JsonValue::Kind::kArray;
    ++at_;  // [
    skip_space();
    if (at_ < s_.size() && s_[at_] == ']') {
      ++at_;
      return Status::ok();
    }
    for (;;) {
      JsonValue item;
      BRICKFMT_RETURN_IF_ERROR(value(&item, depth + 1));
      v->items.push_back(std::move(item));
      skip_space();
      if (at_ < s_.size() && s_[at_] == ',') {
        ++at_;
        continue;
      }
      if (at_ < s_.size() && s_[at_] == ']') {
        ++at_;
        return Status::ok();
      }
      return error("',' or ']'");
    }
  }

  static void append_utf8(std::string* out, std::uint32_t cp) {
    if (cp < 0x80) {
      *out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      *out += static_cast<char>(0xC0 | (cp >> 6));
      *out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      *out += static_cast<char>(0xE0 | (cp >> 12));
      *out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      *out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      *out += static_cast<char>(0xF0 | (cp >> 18));
      *out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      *out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      *out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  bool hex4(std::uint32_t* out) {
    if (at_ + 4 > s_.size()) return false;
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) {
      const char c = s_[at_ + i];
      v <<= 4;
      if (c >= '0' && c <= '9') {
        v |= static_cast<std::uint32_t>(c - '0');
      } else if (c >= 'a' && c <= 'f') {
        v |= static_cast<std::uint32_t>(c - 'a' + 10);
      } else if (c >= 'A' && c <= 'F') {
        v |= static_cast<std::uint32_t>(c - 'A' + 10);
      } else {
        return false;
      }
    }
    at_ += 4;
    *out = v;
    return true;
  }

  Status string(std::string* out) {
    ++at_;  // "
    for (;;) {
      if (at_ >= s_.size()) return error("the closing '\"' of a string");
      const unsigned char c = static_cast<unsigned char>(s_[at_++]);
      if (c == '"') return Status::ok();
      if (c < 0x20) return error("no control character inside a string (escape it)");
      if (c != '\\') {
        *out += static_cast<char>(c);
        continue;
      }
      if (at_ >= s_.size()) return error("an escape after '\\'");
      const char e = s_[at_++];
      switch (e) {
        case '"':
        case '\\':
        case '/':
          *out += e;
          break;
        case 'b':
          *out += '\b';
          break;
        case 'f':
          *out += '\f';
          break;
        case 'n':
          *out += '\n';
          break;
        case 'r':
          *out += '\r';
          break;
        case 't':
          *out += '\t';
          break;
        case 'u': {
          std::uint32_t cp = 0;
          if (!hex4(&cp)) return error("four hexadecimal digits after \\u");
          if (cp >= 0xD800 && cp <= 0xDBFF) {  // a surrogate pair
            std::uint32_t low = 0;
            if (!literal("\\u") || !hex4(&low) || low < 0xDC00 || low > 0xDFFF) {
              return error("the low half of a UTF-16 surrogate pair");
            }
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
            return error("a high surrogate before a low one");
          }
          append_utf8(out, cp);
          break;
        }
        default:
          return error("one of \\\" \\\\ \\/ \\b \\f \\n \\r \\t \\u");
      }
    }
  }

  Status number(JsonValue* v) {
    const std::size_t start = at_;
    auto digits = [&] {
      const std::size_t from = at_;
      while (at_ < s_.size() && s_[at_] >= '0' && s_[at_] <= '9') ++at_;
      return at_ > from;
    };
    if (s_[at_] == '-') ++at_;
    if (at_ < s_.size() && s_[at_] == '0') {
      ++at_;
    } else if (!digits()) {
      return error("a digit");
    }
    if (at_ < s_.size() && s_[at_] == '.') {
      ++at_;
      if (!digits()) return error("a digit after '.'");
    }
    if (at_ < s_.size() && (s_[at_] == 'e' || s_[at_] == 'E')) {
      ++at_;
      if (at_ < s_.size() && (s_[at_] == '+' || s_[at_] == '-')) ++at_;
      if (!digits()) return error("a digit in the exponent");
    }
    v->kind = JsonValue::Kind::kNumber;
    v->text = std::string(s_.substr(start, at_ - start));
    return Status::ok();
  }

  std::string_view s_;
  std::size_t at_ = 0;
};

bool is_integer_text(const std::string& t) { return t.find_first_of(".eE") == std::string::npos; }

}  // namespace

const JsonValue* JsonValue::find(std::string_view key) const {
  for (const auto& [k, v] : members)
    if (k == key) return &v;
  return nullptr;
}

std::optional<std::int64_t> JsonValue::as_int64() const {
  if (kind != Kind::kNumber || !is_integer_text(text)) return std::nullopt;
  std::int64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size()) return std::nullopt;
  return v;
}

std::optional<std::uint64_t> JsonValue::as_uint64() const {
  if (kind != Kind::kNumber || !is_integer_text(text) || text[0] == '-') return std::nullopt;
  std::uint64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size()) return std::nullopt;
  return v;
}

std::optional<double> JsonValue::as_double() const {
  if (kind != Kind::kNumber) return std::nullopt;
  double v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

Result<JsonValue> parse_json(std::string_view text) { return Parser(text).document(); }

std::string json_string(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string json_number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round trip
  return std::string(buf, r.ptr);
}

}  // namespace brickfmt::detail
