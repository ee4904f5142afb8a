// `armctl stream`'s pure parts: a line of the telemetry stream (docs/live-scope.md) read, that
// line as the datagram PlotJuggler's UDP Server reads with its JSON parser, and --udp's
// HOST:PORT. No I/O, so that the unit tests hold each rule.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "base/json.h"

namespace armctl {

// PlotJuggler's UDP server receives into a buffer of this many bytes: a longer datagram is cut,
// its JSON fails to parse, and the server stops. Every datagram stays within it.
inline constexpr std::size_t kPlotJugglerMaxDatagram = 2048;

// The timestamp member of every datagram, the field PlotJuggler is told to use ("use field as
// timestamp if available"). A datagram without it would make PlotJuggler fall back to the
// arrival time for the rest of the session, so a line without it is never sent.
inline constexpr const char* kTimestampField = "time_s";

enum class StreamLineType : std::uint8_t { kFrame, kState, kReload, kEnd, kUnknown };

// One line of the stream (without its newline) as JSON: null when it is not a JSON object.
[[nodiscard]] Json parse_stream_line(std::string_view line);
// What a parsed line is: anything but an object with a known string `type` is kUnknown (the
// reply to the subscription is one: it has no `type`).
[[nodiscard]] StreamLineType stream_line_type(const Json& line);

// The LoopState's number of a state's name as the stream and the CSV write it ("Ready" 0,
// "Running" 1, ...: runtime/tick_record.h's order); nullopt for a name that is no state.
[[nodiscard]] std::optional<int> loop_state_index(std::string_view name);

// The datagram for PlotJuggler: one flat JSON object. A frame keeps its members but `type`, and
// adds `state_index` after a `state` name; an event (state, reload) keeps its members with `type`
// as `event`, and adds `from_index` and `to_index` after the state names. Lines that carry no
// data (the reply, `end`, unknown types), lines without a numeric time_s, and datagrams over
// kPlotJugglerMaxDatagram give nullopt.
[[nodiscard]] std::optional<std::string> plotjuggler_datagram_from_json(const Json& line);
[[nodiscard]] std::optional<std::string> plotjuggler_datagram(std::string_view line);

// --udp HOST:PORT: an IPv4 address or a host name (PlotJuggler's server listens on IPv4), a
// colon, a decimal port in [1, 65535]. A mistake is a UsageError naming --udp.
struct UdpTarget {
  std::string host;
  std::uint16_t port = 0;
};
[[nodiscard]] UdpTarget parse_udp_target(std::string_view text);

}  // namespace armctl
