// The scope's accept side (scope_front.h) as functions of plain data: when a request's bytes
// make a whole request, and what is refused; who is closed to admit a new connection; and when
// a connection is past its deadline (times given, never waited for).
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <vector>

#include "scope/scope_front.h"

namespace armctl::scope {
namespace scope_front_test {

using Verdict = HeadCheck::Verdict;

TEST(ScopeFrontHead, AWholeRequestIsItsHeadAndItsBody) {
  const FrontLimits limits;
  const std::string head = "POST /api/command HTTP/1.1\r\nHost: h\r\nContent-Length: 5\r\n\r\n";
  EXPECT_EQ(check_head("GET / HTTP/1.1\r\nHost: h\r\n", limits).verdict, Verdict::kIncomplete);
  EXPECT_EQ(check_head(head + "{\"a\"", limits).verdict, Verdict::kIncomplete);
  const HeadCheck whole = check_head(head + "{\"a\":1}", limits);
  ASSERT_EQ(whole.verdict, Verdict::kComplete);
  EXPECT_EQ(whole.request_bytes, head.size() + 5) << "what follows is not this request's";
  const HeadCheck get = check_head("GET / HTTP/1.1\nHost: h\n\n", limits);
  EXPECT_EQ(get.verdict, Verdict::kComplete) << "bare line feeds end a head too";
}

TEST(ScopeFrontHead, AHeadOrBodyOverItsBoundIsRefused) {
  FrontLimits limits;
  limits.max_head_bytes = 1024;
  limits.max_body_bytes = 100;
  std::string endless = "GET / HTTP/1.1\r\n";
  while (endless.size() <= 1024) endless += "X-Filler: xxxxxxxxxxxxxxxx\r\n";
  const HeadCheck long_head = check_head(endless, limits);
  EXPECT_EQ(long_head.verdict, Verdict::kRefused) << "refused before its end ever comes";
  EXPECT_EQ(long_head.status, 431);
  const HeadCheck big = check_head("POST / HTTP/1.1\r\nContent-Length: 101\r\n\r\n", limits);
  EXPECT_EQ(big.verdict, Verdict::kRefused);
  EXPECT_EQ(big.status, 413);
}

TEST(ScopeFrontHead, WhatTwoReadersCouldReadDifferentlyIsRefused) {
  const FrontLimits limits;
  for (const char* head : {"GET / HTTP/1.1\r\nHost: a\r\nhost: b\r\n\r\n",
                           "POST / HTTP/1.1\r\nContent-Length: 1\r\nContent-Length: 2\r\n\r\n",
                           "POST / HTTP/1.1\r\nContent-Length: -1\r\n\r\n",
                           "POST / HTTP/1.1\r\nContent-Length: 1, 1\r\n\r\n"}) {
    const HeadCheck h = check_head(head, limits);
    EXPECT_EQ(h.verdict, Verdict::kRefused) << head;
    EXPECT_EQ(h.status, 400) << head;
  }
  const HeadCheck chunked =
      check_head("POST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n", limits);
  EXPECT_EQ(chunked.verdict, Verdict::kRefused);
  EXPECT_EQ(chunked.status, 501);
}

TEST(ScopeFrontAdmission, APeerAtItsCapMakesRoomWithItsOldestUnfinishedRequest) {
  FrontLimits limits;
  limits.max_per_peer = 3;
  limits.max_connections = 10;
  const auto t0 = FrontClock::time_point{} + std::chrono::seconds(100);
  const std::vector<ConnectionView> open{{"uid:1", true, t0 + std::chrono::seconds(2)},
                                         {"uid:1", false, t0},  // with a worker: kept
                                         {"uid:1", true, t0 + std::chrono::seconds(1)},
                                         {"uid:2", true, t0}};
  const Admission a = admit_connection(open, "uid:1", limits);
  EXPECT_TRUE(a.admit);
  EXPECT_EQ(a.evict, std::vector<std::size_t>{2});
  const Admission other = admit_connection(open, "uid:2", limits);
  EXPECT_TRUE(other.admit);
  EXPECT_TRUE(other.evict.empty()) << "another user's connections are not touched";
}

TEST(ScopeFrontAdmission, WhenEveryoneIsAtTheCapThePeerHoldingMostMakesRoom) {
  FrontLimits limits;
  limits.max_per_peer = 10;
  limits.max_connections = 4;
  const auto t0 = FrontClock::time_point{} + std::chrono::seconds(100);
  const std::vector<ConnectionView> open{{"uid:2", true, t0},
                                         {"uid:1", true, t0 + std::chrono::seconds(3)},
                                         {"uid:1", true, t0 + std::chrono::seconds(1)},
                                         {"uid:1", true, t0 + std::chrono::seconds(2)}};
  const Admission a = admit_connection(open, "uid:2", limits);
  EXPECT_TRUE(a.admit);
  EXPECT_EQ(a.evict, std::vector<std::size_t>{2});
  const std::vector<ConnectionView> busy(4, ConnectionView{"uid:1", false, t0});
  EXPECT_FALSE(admit_connection(busy, "uid:2", limits).admit)
      << "none still reading: no one is closed, the new one is refused";
}

TEST(ScopeFrontDeadline, TheWholeRequestAndTheWholeReplyHaveDeadlines) {
  FrontLimits limits;
  limits.request_deadline = std::chrono::milliseconds(5000);
  limits.reply_deadline = std::chrono::milliseconds(10000);
  const auto t0 = FrontClock::time_point{} + std::chrono::seconds(100);
  const FrontClock::time_point none{};
  // However its bytes trickle in, a request is judged from its accept.
  EXPECT_FALSE(front_overdue(true, t0, none, t0 + std::chrono::milliseconds(5000), limits));
  EXPECT_TRUE(front_overdue(true, t0, none, t0 + std::chrono::milliseconds(5001), limits));
  // With a worker: no deadline (the handler's own waits bound it).
  EXPECT_FALSE(front_overdue(false, t0, none, t0 + std::chrono::hours(1), limits));
  const auto began = t0 + std::chrono::seconds(30);
  EXPECT_FALSE(front_overdue(false, t0, began, began + std::chrono::milliseconds(10000), limits));
  EXPECT_TRUE(front_overdue(false, t0, began, began + std::chrono::milliseconds(10001), limits));
}

}  // namespace scope_front_test
}  // namespace armctl::scope
