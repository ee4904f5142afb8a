#include "commands/stream_datagram.h"

#include <charconv>
#include <limits>

#include "cli/cli.h"
#include "runtime/tick_record.h"

namespace armctl {

Json parse_stream_line(std::string_view line) {
  Json j = Json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return Json();
  return j;
}

StreamLineType stream_line_type(const Json& line) {
  const auto type = line.is_object() ? line.find("type") : line.end();
  if (type == line.end() || !type->is_string()) return StreamLineType::kUnknown;
  const std::string& t = type->get_ref<const std::string&>();
  if (t == "frame") return StreamLineType::kFrame;
  if (t == "state") return StreamLineType::kState;
  if (t == "reload") return StreamLineType::kReload;
  if (t == "end") return StreamLineType::kEnd;
  return StreamLineType::kUnknown;
}

std::optional<int> loop_state_index(std::string_view name) {
  // LoopState's values are contiguous from 0 and to_string names each; past the last it answers
  // "unknown", so the walk needs no count of its own that could fall behind the enum.
  for (int i = 0; i <= std::numeric_limits<std::uint8_t>::max(); ++i) {
    const std::string_view known = to_string(static_cast<LoopState>(i));
    if (known == "unknown") break;
    if (known == name) return i;
  }
  return std::nullopt;
}

namespace {

// member (a state's name) into out, then its number as index_name when it names a state.
void add_state(Json& out, const std::string& member, const Json& value,
               const std::string& index_name) {
  out[member] = value;
  if (!value.is_string()) return;
  if (const auto index = loop_state_index(value.get_ref<const std::string&>())) {
    out[index_name] = *index;
  }
}

Json frame_object(const Json& frame) {
  Json out = Json::object();
  for (const auto& [key, value] : frame.items()) {
    if (key == "type") continue;
    if (key == "state") {
      add_state(out, key, value, "state_index");
    } else {
      out[key] = value;
    }
  }
  return out;
}

Json event_object(const Json& event) {
  Json out = Json::object();
  for (const auto& [key, value] : event.items()) {
    if (key == "type") {
      out["event"] = value;
    } else if (key == "from" || key == "to") {
      add_state(out, key, value, key + "_index");
    } else {
      out[key] = value;
    }
  }
  return out;
}

}  // namespace

std::optional<std::string> plotjuggler_datagram_from_json(const Json& line) {
  const StreamLineType type = stream_line_type(line);
  Json out;
  if (type == StreamLineType::kFrame) {
    out = frame_object(line);
  } else if (type == StreamLineType::kState || type == StreamLineType::kReload) {
    out = event_object(line);
  } else {
    return std::nullopt;
  }
  const auto time = out.find(kTimestampField);
  if (time == out.end() || !time->is_number()) return std::nullopt;
  std::string text = json_text(out);
  if (text.size() > kPlotJugglerMaxDatagram) return std::nullopt;
  return text;
}

std::optional<std::string> plotjuggler_datagram(std::string_view line) {
  return plotjuggler_datagram_from_json(parse_stream_line(line));
}

UdpTarget parse_udp_target(std::string_view text) {
  const std::string quoted = "'" + std::string(text) + "'";
  const auto colon = text.rfind(':');
  if (colon == std::string_view::npos || colon == 0) {
    throw UsageError("--udp: expected HOST:PORT (e.g. 127.0.0.1:9870), got " + quoted);
  }
  const std::string_view host = text.substr(0, colon);
  if (host.find(':') != std::string_view::npos) {
    throw UsageError(
        "--udp: the host must be an IPv4 address or a host name (PlotJuggler's UDP "
        "server listens on IPv4), got " +
        quoted);
  }
  const std::string_view port = text.substr(colon + 1);
  unsigned value = 0;
  const auto [end, error] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (port.empty() || error != std::errc() || end != port.data() + port.size() || value == 0 ||
      value > std::numeric_limits<std::uint16_t>::max()) {
    throw UsageError("--udp: the port must be a number from 1 to 65535, got " + quoted);
  }
  return {std::string(host), static_cast<std::uint16_t>(value)};
}

}  // namespace armctl
