// The clients' half of the protocol: every request line a client writes is the request the
// daemon's parse_request reads, and the reply reader names what it cannot read.
#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

#include "protocol/client_messages.h"
#include "protocol/protocol.h"
#include "runtime/telemetry_columns.h"

namespace armctl {
namespace {

struct RoundTrip {
  std::string line;  // as ClientRequest wrote it
  Request read;      // what the daemon must read
};

Request request_of(RequestCommand command) {
  Request r;
  r.command = command;
  return r;
}

std::vector<RoundTrip> every_kind_of_request() {
  std::vector<RoundTrip> out;
  for (const RequestCommand c :
       {RequestCommand::kStatus, RequestCommand::kStart, RequestCommand::kStop,
        RequestCommand::kRelease, RequestCommand::kClearFault, RequestCommand::kReload,
        RequestCommand::kSubscribe}) {
    out.push_back({request_line(c), request_of(c)});
  }
  Request start_file = request_of(RequestCommand::kStart);
  start_file.trajectory = "/srv/rig/circle.yaml";
  out.push_back({ClientRequest(RequestCommand::kStart).trajectory("/srv/rig/circle.yaml").line(),
                 start_file});
  Request start_config = request_of(RequestCommand::kStart);
  start_config.trajectory = "";
  out.push_back({ClientRequest(RequestCommand::kStart).trajectory("").line(), start_config});
  Request reload = request_of(RequestCommand::kReload);
  reload.file = "/srv/rig/gains.yaml";
  reload.force = true;
  out.push_back(
      {ClientRequest(RequestCommand::kReload).file("/srv/rig/gains.yaml").force(true).line(),
       reload});
  Request subscribe = request_of(RequestCommand::kSubscribe);
  subscribe.columns = {3, 1};
  subscribe.rate_hz = 250.0;
  out.push_back({ClientRequest(RequestCommand::kSubscribe)
                     .columns({std::string(kTelemetryColumns[3].name),
                               std::string(kTelemetryColumns[1].name)})
                     .rate_hz(250.0)
                     .line(),
                 subscribe});
  return out;
}

TEST(ClientMessages, EveryRequestIsReadAsTheRequestSent) {
  for (const RoundTrip& trip : every_kind_of_request()) {
    std::string error;
    const std::optional<Request> read = parse_request(trip.line, error);
    ASSERT_TRUE(read.has_value()) << trip.line << ": " << error;
    EXPECT_EQ(*read, trip.read) << trip.line;
  }
}

TEST(ClientMessages, WritesTheLinesTheDaemonIsUsedTo) {
  EXPECT_EQ(request_line(RequestCommand::kStatus), R"({"cmd":"status"})");
  EXPECT_EQ(request_line(RequestCommand::kClearFault), R"({"cmd":"clear-fault"})");
  // The members in one order, whatever order they were given in; force only when true.
  EXPECT_EQ(ClientRequest(RequestCommand::kReload).force(true).file("/a.yaml").line(),
            R"({"cmd":"reload","file":"/a.yaml","force":true})");
  EXPECT_EQ(ClientRequest(RequestCommand::kReload).force(false).line(), R"({"cmd":"reload"})");
  EXPECT_EQ(ClientRequest(RequestCommand::kStart).trajectory("").line(),
            R"({"cmd":"start","trajectory":""})");
  EXPECT_EQ(ClientRequest(RequestCommand::kSubscribe).rate_hz(50.0).columns({"q1", "u2"}).line(),
            R"({"cmd":"subscribe","columns":["q1","u2"],"rate_hz":50.0})");
}

TEST(ClientMessages, ReadsAnOkReplyWithItsMembersInOrder) {
  std::string why;
  const auto reply = read_reply(R"({"ok":true,"state":"Ready","gains":{"kp":1,"kd":2}})", why);
  ASSERT_TRUE(reply.has_value()) << why;
  EXPECT_TRUE(reply->ok);
  EXPECT_EQ(reply->error, "");
  EXPECT_EQ(reply->body.value("state", ""), "Ready");
  EXPECT_EQ(reply->body["gains"].begin().key(), "kp");
}

TEST(ClientMessages, ReadsAnErrorReplyWithItsMessage) {
  std::string why;
  const auto reply = read_reply(R"({"ok":false,"error":"not in Fault"})", why);
  ASSERT_TRUE(reply.has_value()) << why;
  EXPECT_FALSE(reply->ok);
  EXPECT_EQ(reply->error, "not in Fault");
  // An error without a message is shown whole.
  const auto bare = read_reply(R"({"ok":false,"error":7})", why);
  ASSERT_TRUE(bare.has_value());
  EXPECT_EQ(bare->error, R"({"ok":false,"error":7})");
}

TEST(ClientMessages, RefusesWhatIsNoReply) {
  for (const std::string line :
       {"", "not json", "[1,2]", "{}", R"({"ok":"yes"})", R"({"ok":true)", "\"ok\""}) {
    std::string why;
    EXPECT_FALSE(read_reply(line, why).has_value()) << line;
    EXPECT_EQ(why, "unreadable reply: " + line);
  }
}

}  // namespace
}  // namespace armctl
