#include "app/common/protocol.h"

#include <yaml-cpp/yaml.h>

#include <set>

#include "app/common/json.h"

namespace armctl {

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
  YAML::Node root;
  try {
    root = YAML::Load(std::string(line));  // JSON is (for these objects) a subset of YAML
  } catch (const YAML::Exception& e) {
    error = "malformed JSON: " + e.msg;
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
    error = "malformed JSON: " + e.msg;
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
  if (!req.file.empty() && req.cmd != "reload") {
    error = "field 'file' is only for reload";
    return std::nullopt;
  }
  return req;
}

std::string error_response(std::string_view message) {
  return JsonObject().add("ok", false).add("error", message).str();
}

}  // namespace armctl
