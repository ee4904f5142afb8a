// `armctl stream`'s pure parts (commands/stream_datagram.h): a stream line as the
// datagram PlotJuggler's JSON parser reads, the state's number, and --udp's HOST:PORT.
#include <gtest/gtest.h>

#include <optional>
#include <string>

#include "cli/cli.h"
#include "commands/stream_datagram.h"
#include "runtime/telemetry_columns.h"

namespace armctl {
namespace {

TEST(StreamDatagram, AFrameIsItsMembersButType) {
  EXPECT_EQ(
      plotjuggler_datagram(
          R"({"type":"frame","time_s":1.25,"tick":1250,"dropped":0,"y1":0.1061,"ec":-2.5e-05})"),
      R"({"time_s":1.25,"tick":1250,"dropped":0,"y1":0.1061,"ec":-2.5e-05})");
}

TEST(StreamDatagram, EveryDigitOfANumberSurvives) {
  const auto datagram =
      plotjuggler_datagram(R"({"type":"frame","time_s":0.001,"y2":0.10606601717798213})");
  ASSERT_TRUE(datagram);
  EXPECT_EQ(*datagram, R"({"time_s":0.001,"y2":0.10606601717798213})");
}

TEST(StreamDatagram, TheStateNameGetsItsNumberBesideIt) {
  EXPECT_EQ(plotjuggler_datagram(R"({"type":"frame","time_s":2.0,"state":"Running","y1":0.1})"),
            R"({"time_s":2.0,"state":"Running","state_index":1,"y1":0.1})");
  // A name that is no state keeps its place, without a number PlotJuggler would plot wrong.
  EXPECT_EQ(plotjuggler_datagram(R"({"type":"frame","time_s":2.0,"state":"Dancing"})"),
            R"({"time_s":2.0,"state":"Dancing"})");
}

TEST(StreamDatagram, StateNumbersAreTheLoopStatesAsDocumented) {
  // docs/live-scope.md lists these numbers for PlotJuggler's users.
  EXPECT_EQ(loop_state_index("Ready"), 0);
  EXPECT_EQ(loop_state_index("Running"), 1);
  EXPECT_EQ(loop_state_index("Stopping"), 2);
  EXPECT_EQ(loop_state_index("Fault"), 3);
  EXPECT_EQ(loop_state_index("Approaching"), 4);
  EXPECT_EQ(loop_state_index("Holding"), 5);
  EXPECT_EQ(loop_state_index("Releasing"), 6);
  EXPECT_EQ(loop_state_index("unknown"), std::nullopt);
  EXPECT_EQ(loop_state_index("running"), std::nullopt);
  EXPECT_EQ(loop_state_index(""), std::nullopt);
}

TEST(StreamDatagram, NullStaysNullWhichPlotJugglerSkips) {
  EXPECT_EQ(plotjuggler_datagram(R"({"type":"frame","time_s":0.5,"ec_true":null})"),
            R"({"time_s":0.5,"ec_true":null})");
}

TEST(StreamDatagram, EventsAreDatagramsOfTheirOwnWithTheirStatesNumbered) {
  EXPECT_EQ(
      plotjuggler_datagram(
          R"({"type":"state","time_s":0.301,"tick":301,"from":"Approaching","to":"Running","fault":"none","warning":"none"})"),
      R"({"event":"state","time_s":0.301,"tick":301,"from":"Approaching","from_index":4,"to":"Running","to_index":1,"fault":"none","warning":"none"})");
  EXPECT_EQ(
      plotjuggler_datagram(R"({"type":"reload","time_s":3.5,"tick":3500,"config_version":2})"),
      R"({"event":"reload","time_s":3.5,"tick":3500,"config_version":2})");
}

TEST(StreamDatagram, LinesWithoutDataGiveNoDatagram) {
  // The subscription's reply, the end, other types and what is not a JSON object.
  EXPECT_EQ(plotjuggler_datagram(R"({"ok":true,"command":"subscribe","rate_hz":100.0})"),
            std::nullopt);
  EXPECT_EQ(plotjuggler_datagram(R"({"type":"end","reason":"daemon stopping"})"), std::nullopt);
  EXPECT_EQ(plotjuggler_datagram(R"({"type":"later","time_s":1.0})"), std::nullopt);
  EXPECT_EQ(plotjuggler_datagram(R"({"type":7,"time_s":1.0})"), std::nullopt);
  EXPECT_EQ(plotjuggler_datagram("[1, 2]"), std::nullopt);
  EXPECT_EQ(plotjuggler_datagram(R"({"type":"frame","time_s":)"), std::nullopt);
  EXPECT_EQ(plotjuggler_datagram(""), std::nullopt);
}

TEST(StreamDatagram, NoDatagramWithoutANumericTimestamp) {
  // PlotJuggler would take the arrival time instead for the rest of its session.
  EXPECT_EQ(plotjuggler_datagram(R"({"type":"frame","tick":5,"y1":0.1})"), std::nullopt);
  EXPECT_EQ(plotjuggler_datagram(R"({"type":"frame","time_s":"1.0","y1":0.1})"), std::nullopt);
  EXPECT_EQ(plotjuggler_datagram(R"({"type":"state","tick":5,"from":"Ready","to":"Running"})"),
            std::nullopt);
}

TEST(StreamDatagram, AFrameOfEveryColumnFitsPlotJugglersBuffer) {
  // The longest a frame's numbers print (17 digits, a sign and a 3-digit exponent).
  std::string line =
      R"({"type":"frame","time_s":-1.2345678901234567e-300,"tick":18446744073709551615,"dropped":18446744073709551615)";
  for (const TelemetryColumn& c : kTelemetryColumns) {
    line += ",\"" + std::string(c.name) + "\":";
    line += c.name == "state" ? "\"Approaching\"" : "-1.2345678901234567e-300";
  }
  line += "}";
  const auto datagram = plotjuggler_datagram(line);
  ASSERT_TRUE(datagram);
  EXPECT_LE(datagram->size(), kPlotJugglerMaxDatagram);
}

TEST(StreamDatagram, ADatagramOverPlotJugglersBufferIsNotSent) {
  const std::string line = R"({"type":"frame","time_s":1.0,"note":")" +
                           std::string(kPlotJugglerMaxDatagram, 'x') + "\"}";
  EXPECT_EQ(plotjuggler_datagram(line), std::nullopt);
}

TEST(StreamDatagram, StreamLinesAreTyped) {
  const auto type_of = [](const char* line) { return stream_line_type(parse_stream_line(line)); };
  EXPECT_EQ(type_of(R"({"type":"frame","time_s":1.0})"), StreamLineType::kFrame);
  EXPECT_EQ(type_of(R"({"type":"state"})"), StreamLineType::kState);
  EXPECT_EQ(type_of(R"({"type":"reload"})"), StreamLineType::kReload);
  EXPECT_EQ(type_of(R"({"type":"end","reason":"too slow"})"), StreamLineType::kEnd);
  EXPECT_EQ(parse_stream_line(R"({"type":"end","reason":"too slow"})").value("reason", ""),
            "too slow");
  EXPECT_EQ(type_of(R"({"ok":false,"error":"x"})"), StreamLineType::kUnknown);
  EXPECT_EQ(type_of("not json"), StreamLineType::kUnknown);
  EXPECT_TRUE(parse_stream_line("[1]").is_null());
}

TEST(UdpTarget, HostAndPort) {
  const UdpTarget ip = parse_udp_target("127.0.0.1:9870");
  EXPECT_EQ(ip.host, "127.0.0.1");
  EXPECT_EQ(ip.port, 9870);
  const UdpTarget name = parse_udp_target("plot-host.local:65535");
  EXPECT_EQ(name.host, "plot-host.local");
  EXPECT_EQ(name.port, 65535);
  EXPECT_EQ(parse_udp_target("h:1").port, 1);
}

// The UsageError's text for text (the exit status 2 line), or "" if it parsed.
std::string target_error(const std::string& text) {
  try {
    (void)parse_udp_target(text);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(UdpTarget, MistakesNameTheFlagAndWhatWasGiven) {
  const std::string shape = "--udp: expected HOST:PORT (e.g. 127.0.0.1:9870), got ";
  EXPECT_EQ(target_error("127.0.0.1"), shape + "'127.0.0.1'");
  EXPECT_EQ(target_error(":9870"), shape + "':9870'");
  EXPECT_EQ(target_error(""), shape + "''");
  const std::string port = "--udp: the port must be a number from 1 to 65535, got ";
  EXPECT_EQ(target_error("localhost:"), port + "'localhost:'");
  EXPECT_EQ(target_error("localhost:0"), port + "'localhost:0'");
  EXPECT_EQ(target_error("localhost:65536"), port + "'localhost:65536'");
  EXPECT_EQ(target_error("localhost:-1"), port + "'localhost:-1'");
  EXPECT_EQ(target_error("localhost:+80"), port + "'localhost:+80'");
  EXPECT_EQ(target_error("localhost:80x"), port + "'localhost:80x'");
  EXPECT_EQ(target_error("localhost: 80"), port + "'localhost: 80'");
  EXPECT_EQ(target_error("localhost:99999999999999999999"),
            port + "'localhost:99999999999999999999'");
  EXPECT_EQ(target_error("::1:9870"),
            "--udp: the host must be an IPv4 address or a host name (PlotJuggler's UDP server "
            "listens on IPv4), got '::1:9870'");
}

}  // namespace
}  // namespace armctl
