// The control socket's line framer (RequestFramer): what the daemon makes of a client's bytes
// however recv() cuts them. The fuzz target "framer" checks the same against a plain split.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "app/common/protocol.h"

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

}  // namespace
}  // namespace armctl
