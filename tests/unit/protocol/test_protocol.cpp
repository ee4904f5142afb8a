// The control socket's line framer (RequestFramer): what the daemon makes of a client's bytes
// however recv() cuts them. The fuzz target "framer" checks the same against a plain split.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "protocol/protocol.h"
#include "runtime/telemetry_columns.h"

namespace armctl {
namespace {

using Items = std::vector<RequestFramer::Item>;

Items feed_in_chunks(RequestFramer& f, const std::string& stream, std::size_t chunk) {
  Items out;
  for (std::size_t at = 0; at < stream.size(); at += chunk) f.feed(stream.substr(at, chunk), out);
  return out;
}

TEST(RequestFramer, LinesWhateverTheChunks) {
  const std::string stream = "{\"cmd\":\"status\"}\n\n{\"cmd\":\"stop\"}\r\n{\"cmd\":\"st";
  for (std::size_t chunk : {1u, 2u, 3u, 7u, 4096u}) {
    RequestFramer f;
    const Items got = feed_in_chunks(f, stream, chunk);
    ASSERT_EQ(got.size(), 3u) << "chunk " << chunk;
    EXPECT_EQ(got[0].line, "{\"cmd\":\"status\"}");
    EXPECT_EQ(got[1].line, "");  // answered with an error by parse_request, as any bad line
    EXPECT_EQ(got[2].line, "{\"cmd\":\"stop\"}\r");
    for (const auto& item : got) EXPECT_FALSE(item.oversize);
    EXPECT_EQ(f.pending_bytes(), 10u) << "the unfinished request waits for its end";
  }
}

// The tail of an oversize request must not run as a request of its own, even when it arrives
// in a later recv() than the part that crossed the limit.
TEST(RequestFramer, TheTailOfAnOversizeLineIsNeverARequest) {
  RequestFramer f;
  Items got;
  f.feed(std::string(kMaxRequestBytes + 1, ' '), got);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(got[0].oversize);
  EXPECT_EQ(f.pending_bytes(), 0u) << "nothing of it is buffered";
  f.feed("{\"cmd\":\"start\"}\n", got);
  EXPECT_EQ(got.size(), 1u) << "the tail ran as a request";
  f.feed("{\"cmd\":\"status\"}\n", got);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_FALSE(got[1].oversize);
  EXPECT_EQ(got[1].line, "{\"cmd\":\"status\"}");
}

TEST(RequestFramer, TheLimitItselfIsALine) {
  RequestFramer f(8);
  Items got;
  f.feed("12345678\n123456789\n", got);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_FALSE(got[0].oversize);
  EXPECT_EQ(got[0].line, "12345678");
  EXPECT_TRUE(got[1].oversize);
  EXPECT_TRUE(got[1].line.empty());
}

// The protocol is JSON (RFC 8259), strictly: what a YAML reader would let through is
// refused, each with the column and what was expected there.
TEST(ParseRequest, AcceptsJsonWithEscapesInAnyOrder) {
  std::string error;
  auto r = parse_request(R"({"cmd":"status"})", error);
  ASSERT_TRUE(r) << error;
  EXPECT_EQ(r->command, RequestCommand::kStatus);
  r = parse_request(R"( { "file" : "/a b/\u00e9\ud83d\ude00\\\"\/.yaml" , "cmd" : "reload" } )",
                    error);
  ASSERT_TRUE(r) << error;
  EXPECT_EQ(r->command, RequestCommand::kReload);
  EXPECT_EQ(r->file, "/a b/\xc3\xa9\xf0\x9f\x98\x80\\\"/.yaml");
  EXPECT_EQ(error, "");
}

// Malformed JSON is refused at its column, with the parser's (nlohmann's) words for what was
// wrong there and what was expected: the column and those words are checked, not the rest of
// the library's sentence.
TEST(ParseRequest, RefusesWhatIsNotStrictJsonNamingTheColumn) {
  const auto refusal = [](const std::string& line) {
    std::string error;
    EXPECT_FALSE(parse_request(line, error)) << line;
    return error;
  };
  const auto malformed_at = [&](const std::string& line, int column, const std::string& words) {
    const std::string error = refusal(line);
    const std::string head = "malformed JSON at column " + std::to_string(column) + ": ";
    EXPECT_EQ(error.rfind(head, 0), 0u) << line << "\n" << error;
    EXPECT_NE(error.find(words), std::string::npos) << line << "\n" << error;
  };
  malformed_at("{cmd: status}", 2, "parsing object key - invalid literal");
  malformed_at("{cmd: status}", 2, "expected string literal");
  malformed_at("{'cmd': 'status'}", 2, "expected string literal");
  malformed_at(R"({"cmd": stop})", 9, "parsing value - invalid literal");
  malformed_at(R"({"cmd": !!str stop})", 9, "parsing value - invalid literal");
  malformed_at(R"({"cmd":"status",})", 17, "unexpected '}'; expected string literal");
  malformed_at(R"({"cmd":"status"} x)", 18, "expected end of input");
  malformed_at(R"({"cmd":"status")", 16, "unexpected end of input; expected '}'");
  malformed_at("{\"cmd\":\"st\tatus\"}", 11, "control character U+0009 (HT) must be escaped");
  malformed_at(R"({"cmd":"\ud800"})", 15, "U+D800..U+DBFF must be followed by U+DC00..U+DFFF");
  malformed_at(R"({"cmd":"\udc00x"})", 14, "U+DC00..U+DFFF must follow U+D800..U+DBFF");
  malformed_at(R"({"cmd":"\u12g4"})", 13, "'\\u' must be followed by 4 hex digits");
  malformed_at(R"({"x":-})", 7, "invalid number; expected digit after '-'");
  malformed_at(R"({"x":1e400})", 10, "number overflow");
  EXPECT_EQ(refusal(R"({"cmd":"status","cmd":"stop"})"), "field 'cmd' given twice");
  EXPECT_EQ(refusal(R"({"cmd":5})"), "field 'cmd' must be a string");
  EXPECT_EQ(refusal(R"({"cmd":{"a":1}})"), "field 'cmd' must be a string");
  EXPECT_EQ(refusal(R"({"cmd":"status","x":[1,-2.5e3,true,null,{"a":[]}]})"),
            "unknown field 'x' (known: cmd, file, trajectory, columns, rate_hz, force)");
  // A malformed value is reported before its field name is judged.
  malformed_at(R"({"x":[1,})", 9, "parsing value");
  // Nesting is bounded: a deep value is refused, never recursed into without end. 34 levels
  // (the request object and 33 inside it) are read; the 34th '[' would open the 35th.
  EXPECT_EQ(refusal(R"({"x":)" + std::string(100, '[') + std::string(100, ']') + "}"),
            "malformed JSON at column 39: nested too deeply");
  EXPECT_EQ(refusal(R"({"x":)" + std::string(33, '[') + std::string(33, ']') + "}"),
            "unknown field 'x' (known: cmd, file, trajectory, columns, rate_hz, force)");
  EXPECT_EQ(refusal(R"({"x":)" + std::string(33, '[') + "7" + std::string(33, ']') + "}"),
            "malformed JSON at column 39: nested too deeply");
  EXPECT_EQ(refusal(R"({"x":)" + std::string(32, '[') + R"({"k":1})" + std::string(32, ']') + "}"),
            "malformed JSON at column 43: nested too deeply");
}

// start's trajectory: absent (the one in force), "" (the config file's own) or a file; for start
// only, and never a name with a NUL in it.
TEST(ParseRequest, StartTakesATrajectoryFieldThatNoOtherCommandTakes) {
  std::string error;
  auto r = parse_request(R"({"cmd":"start"})", error);
  ASSERT_TRUE(r) << error;
  EXPECT_FALSE(r->trajectory);
  r = parse_request(R"({"cmd":"start","trajectory":""})", error);
  ASSERT_TRUE(r) << error;
  EXPECT_EQ(r->trajectory, std::string());
  r = parse_request(R"({"trajectory":"/lab/fig8.yaml","cmd":"start"})", error);
  ASSERT_TRUE(r) << error;
  EXPECT_EQ(r->trajectory, std::string("/lab/fig8.yaml"));
  EXPECT_EQ(r->file, "");
  EXPECT_FALSE(parse_request(R"({"cmd":"reload","trajectory":"/a.yaml"})", error));
  EXPECT_EQ(error, "field 'trajectory' is only for start");
  EXPECT_FALSE(parse_request(R"({"cmd":"start","file":"/a.yaml"})", error));
  EXPECT_EQ(error, "field 'file' is only for reload");
  EXPECT_FALSE(parse_request(R"({"cmd":"start","trajectory":"/a\u0000b"})", error));
  EXPECT_EQ(error, "field 'trajectory' holds a NUL character");
  EXPECT_FALSE(parse_request(R"({"cmd":"start","trajectory":"a","trajectory":"b"})", error));
  EXPECT_EQ(error, "field 'trajectory' given twice");
  EXPECT_FALSE(parse_request(R"({"cmd":"start","trajectory":1})", error));
  EXPECT_EQ(error, "field 'trajectory' must be a string");
}

// reload: "force": true lets a gain step past limits.max_gain_step_factor; a boolean, and for
// reload only.
TEST(ParseRequest, ReloadTakesAForceFlagThatNoOtherCommandTakes) {
  std::string error;
  auto r = parse_request(R"({"cmd":"reload"})", error);
  ASSERT_TRUE(r) << error;
  EXPECT_FALSE(r->force);
  r = parse_request(R"({"force":true,"cmd":"reload","file":"/a.yaml"})", error);
  ASSERT_TRUE(r) << error;
  EXPECT_TRUE(r->force);
  EXPECT_EQ(r->file, "/a.yaml");
  r = parse_request(R"({"cmd":"reload","force":false})", error);
  ASSERT_TRUE(r) << error;
  EXPECT_FALSE(r->force);
  EXPECT_FALSE(parse_request(R"({"cmd":"start","force":true})", error));
  EXPECT_EQ(error, "field 'force' is only for reload");
  EXPECT_FALSE(parse_request(R"({"cmd":"reload","force":"yes"})", error));
  EXPECT_EQ(error, "field 'force' must be true or false");
  EXPECT_FALSE(parse_request(R"({"cmd":"reload","force":1})", error));
  EXPECT_EQ(error, "field 'force' must be true or false");
  EXPECT_FALSE(parse_request(R"({"cmd":"reload","force":true,"force":true})", error));
  EXPECT_EQ(error, "field 'force' given twice");
}

// subscribe: columns by name (each once, all when absent) and a rate; neither for any other
// command. Both are read once here, into column indices and a number.
TEST(ParseRequest, SubscribeTakesColumnsByNameAndARate) {
  const auto refusal = [](const std::string& line) {
    std::string error;
    EXPECT_FALSE(parse_request(line, error)) << line;
    return error;
  };
  std::string error;
  auto r = parse_request(R"({"cmd":"subscribe"})", error);
  ASSERT_TRUE(r) << error;
  EXPECT_EQ(r->command, RequestCommand::kSubscribe);
  EXPECT_TRUE(r->columns.empty());
  EXPECT_EQ(r->rate_hz, kDefaultStreamRateHz);
  r = parse_request(R"({"rate_hz":250,"cmd":"subscribe","columns":["ec","y1","state"]})", error);
  ASSERT_TRUE(r) << error;
  EXPECT_EQ(r->rate_hz, 250.0);
  ASSERT_EQ(r->columns.size(), 3u);
  EXPECT_EQ(kTelemetryColumns[r->columns[0]].name, "ec");
  EXPECT_EQ(kTelemetryColumns[r->columns[1]].name, "y1");
  EXPECT_EQ(kTelemetryColumns[r->columns[2]].name, "state");
  r = parse_request(R"({"cmd":"subscribe","rate_hz":0.5e1})", error);
  ASSERT_TRUE(r) << error;
  EXPECT_EQ(r->rate_hz, 5.0);

  EXPECT_EQ(refusal(R"({"cmd":"subscribe","columns":["y1","nope"]})"),
            "field 'columns': no telemetry column 'nope' (README, \"Telemetry columns\")");
  EXPECT_EQ(refusal(R"({"cmd":"subscribe","columns":["y1","y1"]})"),
            "field 'columns' names 'y1' twice");
  EXPECT_EQ(refusal(R"({"cmd":"subscribe","columns":[]})"),
            "field 'columns' is empty (leave it out for every column)");
  EXPECT_EQ(refusal(R"({"cmd":"subscribe","columns":"y1"})"),
            "field 'columns' must be an array of column names");
  EXPECT_EQ(refusal(R"({"cmd":"subscribe","columns":["y1",2]})"),
            "field 'columns' must be an array of column names");
  EXPECT_EQ(refusal(R"({"cmd":"subscribe","columns":[["y1"]]})"),
            "field 'columns' must be an array of column names");
  EXPECT_EQ(refusal(R"({"cmd":"subscribe","rate_hz":"100"})"), "field 'rate_hz' must be a number");
  EXPECT_EQ(refusal(R"({"cmd":"subscribe","rate_hz":0})"),
            "field 'rate_hz' must be a positive number of Hz");
  EXPECT_EQ(refusal(R"({"cmd":"subscribe","rate_hz":-3})"),
            "field 'rate_hz' must be a positive number of Hz");
  EXPECT_EQ(refusal(R"({"cmd":"subscribe","rate_hz":1,"rate_hz":2})"),
            "field 'rate_hz' given twice");
  EXPECT_EQ(refusal(R"({"cmd":"status","rate_hz":10})"), "field 'rate_hz' is only for subscribe");
  EXPECT_EQ(refusal(R"({"cmd":"start","columns":["y1"]})"),
            "field 'columns' is only for subscribe");
}

}  // namespace
}  // namespace armctl
