#include "app/common/protocol.h"

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <set>

#include "app/common/json.h"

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

// yaml-cpp's messages quote the offending character, which may be one byte of a multi-byte one
// ("unknown escape character: \xd8"): such bytes become '?' so that the reply stays valid JSON.
std::string yaml_message(const YAML::Exception& e) {
  std::string m = e.msg;
  for (std::size_t i = 0; i < m.size();) {
    const std::size_t n = utf8_length(m, i);
    if (n == 0) m[i] = '?';
    i += n == 0 ? 1 : n;
  }
  return "malformed JSON: " + m;
}

}  // namespace

std::optional<Request> parse_request(std::string_view line, std::string& error) {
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
  YAML::Node root;
  try {
    root = YAML::Load(std::string(line));  // JSON is (for these objects) a subset of YAML
  } catch (const YAML::Exception& e) {
    error = yaml_message(e);
    return std::nullopt;
  }
  if (!root.IsMap()) {
    error = "expected a JSON object";
    return std::nullopt;
  }
  Request req;
  try {
    for (const auto& kv : root) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "";
      // yaml-cpp decodes the escapes "\N" and "\_" (U+0085, U+00A0) to one raw byte, not to
      // UTF-8, so a valid line can still yield text that is not.
      if (!is_utf8(key) || (kv.second.IsScalar() && !is_utf8(kv.second.Scalar()))) {
        error = "a field name or value is not valid UTF-8 once unescaped";
        return std::nullopt;
      }
      if (key != "cmd" && key != "file") {
        error = "unknown field '" + key + "' (known: cmd, file)";
        return std::nullopt;
      }
      if (!kv.second.IsScalar()) {
        error = "field '" + key + "' must be a string";
        return std::nullopt;
      }
      (key == "cmd" ? req.cmd : req.file) = kv.second.Scalar();
    }
  } catch (const YAML::Exception& e) {
    error = yaml_message(e);
    return std::nullopt;
  }
  static const std::set<std::string> kCommands{"status", "start", "stop", "clear-fault", "reload"};
  if (req.cmd.empty()) {
    error = "missing field 'cmd'";
    return std::nullopt;
  }
  if (!kCommands.count(req.cmd)) {
    error = "unknown command '" + req.cmd + "' (known: status, start, stop, clear-fault, reload)";
    return std::nullopt;
  }
  if (req.file.find('\0') != std::string::npos) {
    error = "field 'file' holds a NUL character";  // "\0" in YAML: no path can
    return std::nullopt;
  }
  if (!req.file.empty() && req.cmd != "reload") {
    error = "field 'file' is only for reload";
    return std::nullopt;
  }
  return req;
}

std::string error_response(std::string_view message) {
  return JsonObject().add("ok", false).add("error", message).str();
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
