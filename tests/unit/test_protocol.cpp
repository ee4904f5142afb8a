// The control socket's line framer (RequestFramer): what the daemon makes of a client's bytes
// however recv() cuts them. The fuzz target "framer" checks the same against a plain split.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "protocol/protocol.h"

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

// The protocol is JSON (RFC 8259), strictly: what yaml-cpp used to let through as YAML is
// refused, each with the column and what was expected there.
TEST(ParseRequest, AcceptsJsonWithEscapesInAnyOrder) {
  std::string error;
  auto r = parse_request(R"({"cmd":"status"})", error);
  ASSERT_TRUE(r) << error;
  EXPECT_EQ(r->cmd, "status");
  r = parse_request(R"( { "file" : "/a b/\u00e9\ud83d\ude00\\\"\/.yaml" , "cmd" : "reload" } )",
                    error);
  ASSERT_TRUE(r) << error;
  EXPECT_EQ(r->cmd, "reload");
  EXPECT_EQ(r->file, "/a b/\xc3\xa9\xf0\x9f\x98\x80\\\"/.yaml");
  EXPECT_EQ(error, "");
}

TEST(ParseRequest, RefusesWhatIsNotStrictJsonNamingTheColumn) {
  const auto refusal = [](const std::string& line) {
    std::string error;
    EXPECT_FALSE(parse_request(line, error)) << line;
    return error;
  };
  EXPECT_EQ(refusal("{cmd: status}"),
            "malformed JSON at column 2: expected a field name in double quotes");
  EXPECT_EQ(refusal("{'cmd': 'status'}"),
            "malformed JSON at column 2: expected a field name in double quotes");
  EXPECT_EQ(refusal(R"({"cmd": stop})"), "malformed JSON at column 9: expected a value");
  EXPECT_EQ(refusal(R"({"cmd": !!str stop})"), "malformed JSON at column 9: expected a value");
  EXPECT_EQ(refusal(R"({"cmd":"status",})"),
            "malformed JSON at column 17: expected a field name in double quotes");
  EXPECT_EQ(refusal(R"({"cmd":"status"} x)"), "malformed JSON at column 18: text after the object");
  EXPECT_EQ(refusal(R"({"cmd":"status")"), "malformed JSON at column 16: expected ',' or '}'");
  EXPECT_EQ(refusal("{\"cmd\":\"st\tatus\"}"),
            "malformed JSON at column 11: control character in a string");
  EXPECT_EQ(refusal(R"({"cmd":"\ud800"})"),
            "malformed JSON at column 15: a high surrogate without its low half");
  EXPECT_EQ(refusal(R"({"cmd":"\udc00x"})"), "malformed JSON at column 15: a lone low surrogate");
  EXPECT_EQ(refusal(R"({"cmd":"\u12g4"})"),
            "malformed JSON at column 14: expected 4 hex digits after \\u");
  EXPECT_EQ(refusal(R"({"x":-})"), "malformed JSON at column 7: expected a value");
  EXPECT_EQ(refusal(R"({"cmd":"status","cmd":"stop"})"), "field 'cmd' given twice");
  EXPECT_EQ(refusal(R"({"cmd":5})"), "field 'cmd' must be a string");
  EXPECT_EQ(refusal(R"({"cmd":"status","x":[1,-2.5e3,true,null,{"a":[]}]})"),
            "unknown field 'x' (known: cmd, file, trajectory)");
  // Nesting is bounded: a deep value is refused, never recursed into without end.
  EXPECT_EQ(refusal(R"({"x":)" + std::string(100, '[') + std::string(100, ']') + "}"),
            "malformed JSON at column 39: nested too deeply");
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

}  // namespace
}  // namespace armctl
