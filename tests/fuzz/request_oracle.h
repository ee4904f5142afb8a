// The fuzz target's independent oracle for parse_request: a hand-written strict reader of one
// JSON object (RFC 8259) and its own UTF-8 check, written apart from the protocol's (nlohmann's
// SAX parser, base/utf8.h) so that a bug in either shows as a difference. fuzz_request checks
// that both accept exactly the same lines and read the same request from them. Only
// fuzz_targets.cpp and the unit tests include it.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/protocol.h"

namespace armctl::fuzz::oracle {

// The well-formed UTF-8 byte sequences of the Unicode Standard (chapter 3, table 3-7), each as
// the range every one of its bytes may take: no overlong forms, no surrogates, nothing beyond
// U+10FFFF. Read by ranges, not by decoding bits as the protocol does, so that a slip in either
// shows as a difference.
struct Utf8Form {
  std::size_t length;
  unsigned char low[4], high[4];
};
inline constexpr Utf8Form kUtf8Forms[] = {
    {1, {0x00}, {0x7F}},
    {2, {0xC2, 0x80}, {0xDF, 0xBF}},
    {3, {0xE0, 0xA0, 0x80}, {0xE0, 0xBF, 0xBF}},
    {3, {0xE1, 0x80, 0x80}, {0xEC, 0xBF, 0xBF}},
    {3, {0xED, 0x80, 0x80}, {0xED, 0x9F, 0xBF}},
    {3, {0xEE, 0x80, 0x80}, {0xEF, 0xBF, 0xBF}},
    {4, {0xF0, 0x90, 0x80, 0x80}, {0xF0, 0xBF, 0xBF, 0xBF}},
    {4, {0xF1, 0x80, 0x80, 0x80}, {0xF3, 0xBF, 0xBF, 0xBF}},
    {4, {0xF4, 0x80, 0x80, 0x80}, {0xF4, 0x8F, 0xBF, 0xBF}},
};

// The length of the well-formed sequence at s[i], or 0 if none starts there.
inline std::size_t utf8_length(std::string_view s, std::size_t i) {
  for (const Utf8Form& form : kUtf8Forms) {
    if (s.size() - i < form.length) continue;
    std::size_t k = 0;
    while (k < form.length && static_cast<unsigned char>(s[i + k]) >= form.low[k] &&
           static_cast<unsigned char>(s[i + k]) <= form.high[k]) {
      ++k;
    }
    if (k == form.length) return form.length;
  }
  return 0;
}

// Whether all of s is a run of well-formed sequences.
inline bool is_utf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const std::size_t n = utf8_length(s, i);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

// A strict reader of one JSON object (RFC 8259) whose members the protocol knows: string
// values are decoded, any other value is checked and skipped so that the error can say what
// was wrong with it. Errors give the 1-based column of the offending byte.
class JsonObjectReader {
 public:
  explicit JsonObjectReader(std::string_view text) : s_(text) {}

  // Calls member(key, value) for each member, in order: a string, a number, a boolean or an
  // array of strings is read, any other value checked and passed as kOther. False with `error` set
  // on malformed text, or as soon as member() refuses one (it sets `error` itself).
  template <typename Member>
  bool read(Member&& member, std::string& error) {
    skip_ws();
    if (!eat('{')) return fail("expected '{'", error);
    skip_ws();
    if (eat('}')) return end(error);
    for (;;) {
      std::string key;
      skip_ws();
      if (peek() != '"') return fail("expected a field name in double quotes", error);
      if (!string(key, error)) return false;
      skip_ws();
      if (!eat(':')) return fail("expected ':' after the field name", error);
      skip_ws();
      RequestValue value;
      if (peek() == '"') {
        value.kind = RequestValue::Kind::kString;
        if (!string(value.text, error)) return false;
      } else {
        const std::size_t from = i_;
        if (!skip_value(0, error)) return false;
        classify(s_.substr(from, i_ - from), value);
      }
      if (!member(key, std::move(value))) return false;
      skip_ws();
      if (eat('}')) return end(error);
      if (!eat(',')) return fail("expected ',' or '}'", error);
    }
  }

 private:
  static constexpr int kMaxDepth = 32;

  // A value read well by skip_value: a number, an array holding strings only, a boolean, or
  // other.
  static void classify(std::string_view text, RequestValue& value) {
    const char c = text.front();
    if (c == '-' || (c >= '0' && c <= '9')) {
      value.kind = RequestValue::Kind::kNumber;
      value.number = std::strtod(std::string(text).c_str(), nullptr);
    } else if (c == '[' && JsonObjectReader(text).string_array(value.strings)) {
      value.kind = RequestValue::Kind::kStringArray;
    } else if (text == "true" || text == "false") {
      value.kind = RequestValue::Kind::kBool;
      value.flag = text == "true";
    }
  }
  // At a well-formed array: true if its elements are all strings (decoded into out).
  bool string_array(std::vector<std::string>& out) {
    std::string ignored;
    ++i_;
    skip_ws();
    if (eat(']')) return true;
    for (;;) {
      skip_ws();
      if (peek() != '"') return false;
      out.emplace_back();
      if (!string(out.back(), ignored)) return false;
      skip_ws();
      if (eat(']')) return true;
      if (!eat(',')) return false;
    }
  }

  [[nodiscard]] char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  bool eat(char c) {
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  void skip_ws() {
    while (i_ < s_.size() &&
           (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\r' || s_[i_] == '\n')) {
      ++i_;
    }
  }
  bool fail(const char* what, std::string& error) const {
    error = "malformed JSON at column " + std::to_string(i_ + 1) + ": " + what;
    return false;
  }
  bool end(std::string& error) {
    skip_ws();
    return i_ == s_.size() || fail("text after the object", error);
  }
  bool hex4(std::uint32_t& v) {
    if (i_ + 4 > s_.size()) return false;
    v = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = s_[i_++];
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
    return true;
  }
  static void append_utf8(std::string& out, std::uint32_t cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }
  // At the opening quote. The line is valid UTF-8 already (parse_request checks first), so
  // only the escapes need decoding.
  bool string(std::string& out, std::string& error) {
    ++i_;
    for (;;) {
      if (i_ >= s_.size()) return fail("unterminated string", error);
      const char c = s_[i_];
      if (c == '"') {
        ++i_;
        return true;
      }
      if (static_cast<unsigned char>(c) < 0x20) return fail("control character in a string", error);
      if (c != '\\') {
        out += c;
        ++i_;
        continue;
      }
      ++i_;
      const char e = peek();
      ++i_;
      switch (e) {
        case '"':
          out += '"';
          break;
        case '\\':
          out += '\\';
          break;
        case '/':
          out += '/';
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          std::uint32_t cp = 0;
          if (!hex4(cp)) return fail("expected 4 hex digits after \\u", error);
          if (cp >= 0xDC00 && cp <= 0xDFFF) return fail("a lone low surrogate", error);
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            std::uint32_t lo = 0;
            if (!eat('\\') || !eat('u') || !hex4(lo) || lo < 0xDC00 || lo > 0xDFFF) {
              return fail("a high surrogate without its low half", error);
            }
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          }
          append_utf8(out, cp);
          break;
        }
        default:
          i_ -= 2;  // the column of the backslash
          return fail("unknown escape in a string", error);
      }
    }
  }
  bool literal(std::string_view word) {
    if (s_.substr(i_, word.size()) != word) return false;
    i_ += word.size();
    return true;
  }
  bool digits() {
    const std::size_t from = i_;
    while (i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9') ++i_;
    return i_ > from;
  }
  bool number() {
    eat('-');
    if (!eat('0') && !digits()) return false;
    if (eat('.') && !digits()) return false;
    if (eat('e') || eat('E')) {
      if (!eat('+')) eat('-');
      if (!digits()) return false;
    }
    return true;
  }
  bool skip_value(int depth, std::string& error) {
    if (depth > kMaxDepth) return fail("nested too deeply", error);
    const char c = peek();
    if (c == '"') {
      std::string ignored;
      return string(ignored, error);
    }
    if (c == '{' || c == '[') {
      const char close = c == '{' ? '}' : ']';
      ++i_;
      skip_ws();
      if (eat(close)) return true;
      for (;;) {
        skip_ws();
        if (c == '{') {
          std::string ignored;
          if (peek() != '"') return fail("expected a field name in double quotes", error);
          if (!string(ignored, error)) return false;
          skip_ws();
          if (!eat(':')) return fail("expected ':' after the field name", error);
          skip_ws();
        }
        if (!skip_value(depth + 1, error)) return false;
        skip_ws();
        if (eat(close)) return true;
        if (!eat(',')) return fail(c == '{' ? "expected ',' or '}'" : "expected ',' or ']'", error);
      }
    }
    if (literal("true") || literal("false") || literal("null")) return true;
    if ((c == '-' || (c >= '0' && c <= '9')) && number()) return true;
    return fail("expected a value", error);
  }

  std::string_view s_;
  std::size_t i_ = 0;
};

inline std::optional<Request> parse_request(std::string_view line, std::string& error) {
  error.clear();
  if (line.size() > kMaxRequestBytes) {
    error = "request longer than 4096 bytes";
    return std::nullopt;
  }
  std::size_t first = line.find_first_not_of(" \t\r");
  if (first == std::string_view::npos || line[first] != '{') {
    error = "expected a JSON object like {\"cmd\":\"status\"}";
    return std::nullopt;
  }
  for (const char c : line) {
    if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\r') {
      error = "control characters in request";
      return std::nullopt;
    }
  }
  if (!is_utf8(line)) {
    error = "request is not valid UTF-8";
    return std::nullopt;
  }
  // What the members mean is the protocol's own (RequestBuilder): the oracle is for the reading.
  RequestBuilder builder;
  const bool taken = JsonObjectReader(line).read(
      [&](const std::string& key, RequestValue value) {
        return builder.take(key, std::move(value), error);
      },
      error);
  if (!taken) return std::nullopt;
  return builder.finish(error);
}

}  // namespace armctl::fuzz::oracle
