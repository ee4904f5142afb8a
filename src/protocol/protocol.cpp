#include "protocol/protocol.h"

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "protocol/json.h"

namespace armctl {

namespace {

// The length of the UTF-8 character at s[i], or 0 if the bytes there are not one (RFC 3629:
// no overlong forms, no surrogates, nothing beyond U+10FFFF).
std::size_t utf8_length(std::string_view s, std::size_t i) {
  const auto b = static_cast<unsigned char>(s[i]);
  if (b < 0x80) return 1;
  std::size_t n = 0;
  std::uint32_t cp = 0, min = 0;
  if ((b & 0xE0) == 0xC0) {
    n = 1, cp = b & 0x1Fu, min = 0x80;
  } else if ((b & 0xF0) == 0xE0) {
    n = 2, cp = b & 0x0Fu, min = 0x800;
  } else if ((b & 0xF8) == 0xF0) {
    n = 3, cp = b & 0x07u, min = 0x10000;
  } else {
    return 0;
  }
  if (i + n >= s.size()) return 0;
  for (std::size_t k = 1; k <= n; ++k) {
    const auto c = static_cast<unsigned char>(s[i + k]);
    if ((c & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (c & 0x3Fu);
  }
  if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n + 1;
}

// JSON text is UTF-8, and the reply echoes parts of the request: a byte that is not UTF-8 would
// make the daemon's reply invalid JSON for the client.
bool is_utf8(std::string_view s) {
  for (std::size_t i = 0, n = 0; i < s.size(); i += n) {
    if ((n = utf8_length(s, i)) == 0) return false;
  }
  return true;
}

// A value nested deeper than this is refused (the top-level object is level 1), so that no
// request can make a reader recurse without end or a reply quote a huge structure.
constexpr std::size_t kMaxLevels = 34;

// The column (1-based) of the first value more than kMaxLevels deep in text that is valid JSON
// up to that value: the SAX events below carry no position, so it is found again here.
std::size_t column_of_deep_value(std::string_view s) {
  std::vector<char> open;  // '{' or '[' of each container around the byte read
  bool key_next = false;   // a '"' here starts a field name, not a value
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == ':') continue;
    if (c == ',') {
      key_next = !open.empty() && open.back() == '{';
      continue;
    }
    if (c == '}' || c == ']') {
      if (!open.empty()) open.pop_back();
      continue;
    }
    const bool is_key = key_next && c == '"';
    key_next = false;
    if (!is_key && open.size() >= kMaxLevels) return i + 1;
    if (c == '{' || c == '[') {
      open.push_back(c);
      key_next = c == '{';
    } else if (c == '"') {
      for (++i; i < s.size() && s[i] != '"'; ++i) {
        if (s[i] == '\\') ++i;
      }
    } else {
      while (i + 1 < s.size() && std::string_view(" \t\r\n,:]}").find(s[i + 1]) == s.npos) ++i;
    }
  }
  return s.size() + 1;
}

// nlohmann's parse error without its "[json.exception...] parse error at line 1, column N: "
// prefix: what was wrong and what was expected there. Its "last read: '...'" quotes the bytes
// it stopped in, which can end inside a UTF-8 character: any byte that does not begin a whole
// one becomes '?', so that the reply carries the message back unchanged (a fuzz finding).
std::string library_reason(const nlohmann::detail::exception& ex) {
  const std::string_view what = ex.what();
  const std::size_t column = what.find("column ");
  std::size_t from = what.find(": ", column == what.npos ? 0 : column);
  if (column == what.npos) from = what.find("] ");  // e.g. a number too large for a double
  const std::string_view reason = from == what.npos ? what : what.substr(from + 2);
  std::string out;
  out.reserve(reason.size());
  for (std::size_t i = 0; i < reason.size();) {
    const std::size_t n = utf8_length(reason, i);
    if (n == 0) {
      out += '?';
      ++i;
    } else {
      out.append(reason.substr(i, n));
      i += n;
    }
  }
  return out;
}

// Reads one request object (RFC 8259, strictly: nlohmann's SAX parser) and hands each
// top-level member to `member(key, string value or nullopt)` once its value is complete, so
// that a malformed value is reported before its field name is judged. Values below the top
// level are checked by the parser and dropped.
template <typename Member>
class RequestSax final : public nlohmann::json_sax<nlohmann::json> {
 public:
  RequestSax(std::string_view text, Member& member, std::string& error)
      : text_(text), member_(member), error_(error) {}

  bool null() override { return scalar(); }
  bool boolean(bool /*value*/) override { return scalar(); }
  bool number_integer(number_integer_t /*value*/) override { return scalar(); }
  bool number_unsigned(number_unsigned_t /*value*/) override { return scalar(); }
  bool number_float(number_float_t /*value*/, const string_t& /*text*/) override {
    return scalar();
  }
  bool string(string_t& value) override {
    if (!room_for_a_value()) return false;
    return level_ != 1 || member_(key_, std::optional<std::string>(std::move(value)));
  }
  bool binary(binary_t& /*value*/) override { return scalar(); }  // never from JSON text
  bool key(string_t& value) override {
    if (level_ == 1) key_ = std::move(value);
    return true;
  }
  bool start_object(std::size_t /*elements*/) override { return open(); }
  bool start_array(std::size_t /*elements*/) override { return open(); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }
  bool parse_error(std::size_t position, const std::string& /*last_token*/,
                   const nlohmann::detail::exception& ex) override {
    error_ = "malformed JSON at column " + std::to_string(position) + ": " + library_reason(ex);
    return false;
  }

 private:
  bool room_for_a_value() {
    if (level_ < kMaxLevels) return true;
    error_ = "malformed JSON at column " + std::to_string(column_of_deep_value(text_)) +
             ": nested too deeply";
    return false;
  }
  bool scalar() {
    if (!room_for_a_value()) return false;
    return level_ != 1 || member_(key_, std::nullopt);
  }
  bool open() {
    if (level_ > 0 && !room_for_a_value()) return false;
    ++level_;
    return true;
  }
  bool close() {
    --level_;
    return level_ != 1 || member_(key_, std::nullopt);  // a member's object or array ended
  }

  std::string_view text_;
  Member& member_;
  std::string& error_;
  std::size_t level_ = 0;  // containers open around the event
  std::string key_;        // the top-level member being read
};

}  // namespace

std::optional<Request> parse_request(std::string_view line, std::string& error) {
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
  Request req;
  bool have_cmd = false, have_file = false, have_trajectory = false;
  auto member = [&](const std::string& key, const std::optional<std::string>& value) {
    if (key != "cmd" && key != "file" && key != "trajectory") {
      error = "unknown field '" + key + "' (known: cmd, file, trajectory)";
      return false;
    }
    if (!value) {
      error = "field '" + key + "' must be a string";
      return false;
    }
    bool& seen = key == "cmd" ? have_cmd : key == "file" ? have_file : have_trajectory;
    if (seen) {
      error = "field '" + key + "' given twice";
      return false;
    }
    seen = true;
    if (key == "cmd") {
      req.cmd = *value;
    } else if (key == "file") {
      req.file = *value;
    } else {
      req.trajectory = *value;
    }
    return true;
  };
  RequestSax<decltype(member)> sax(line, member, error);
  if (!nlohmann::json::sax_parse(line, &sax)) return std::nullopt;
  static const std::set<std::string> kCommands{"status",  "start",       "stop",
                                               "release", "clear-fault", "reload"};
  if (req.cmd.empty()) {
    error = "missing field 'cmd'";
    return std::nullopt;
  }
  if (!kCommands.count(req.cmd)) {
    error = "unknown command '" + req.cmd +
            "' (known: status, start, stop, release, clear-fault, reload)";
    return std::nullopt;
  }
  if (req.file.find('\0') != std::string::npos) {
    error = "field 'file' holds a NUL character";  // "\u0000": no path can
    return std::nullopt;
  }
  if (!req.file.empty() && req.cmd != "reload") {
    error = "field 'file' is only for reload";
    return std::nullopt;
  }
  if (req.trajectory) {
    if (req.cmd != "start") {
      error = "field 'trajectory' is only for start";
      return std::nullopt;
    }
    if (req.trajectory->find('\0') != std::string::npos) {
      error = "field 'trajectory' holds a NUL character";
      return std::nullopt;
    }
  }
  return req;
}

std::string error_response(std::string_view message) {
  return json_text(Json{{"ok", false}, {"error", std::string(message)}});
}

void RequestFramer::feed(std::string_view bytes, std::vector<Item>& out) {
  while (!bytes.empty()) {
    const std::size_t nl = bytes.find('\n');
    const std::string_view piece = bytes.substr(0, nl);
    if (!discarding_) {
      if (partial_.size() + piece.size() > max_line_bytes_) {
        out.push_back({true, {}});
        partial_.clear();
        discarding_ = true;
      } else {
        partial_.append(piece);
      }
    }
    if (nl == std::string_view::npos) return;
    if (!discarding_) out.push_back({false, std::move(partial_)});
    partial_.clear();
    discarding_ = false;
    bytes.remove_prefix(nl + 1);
  }
}

}  // namespace armctl
