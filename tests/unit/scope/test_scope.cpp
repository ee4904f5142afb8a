// armctl scope's pure parts: the control token, the Host and Origin checks against DNS
// rebinding and cross-site POSTs, the frame buffer's since-sequence answers and bounds, and the
// gains merged into a new configuration file.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>

#include "config/config.h"
#include "scope/scope_frames.h"
#include "scope/scope_gains.h"
#include "scope/scope_security.h"
#include "support/test_support.h"

namespace armctl {
namespace {

using scope::FrameBuffer;

TEST(ScopeToken, RandomHexOf256Bits) {
  const std::string a = scope::new_token(), b = scope::new_token();
  EXPECT_EQ(a.size(), 64u);
  EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos) << a;
  EXPECT_NE(a, b);
}

TEST(ScopeToken, MatchesOnlyTheWholeToken) {
  const std::string t = scope::new_token();
  EXPECT_TRUE(scope::token_matches(t, t));
  EXPECT_FALSE(scope::token_matches("", t));
  EXPECT_FALSE(scope::token_matches(t.substr(0, 63), t));
  EXPECT_FALSE(scope::token_matches(t + "0", t));
  std::string flipped = t;
  flipped.back() = flipped.back() == '0' ? '1' : '0';
  EXPECT_FALSE(scope::token_matches(flipped, t));
  EXPECT_FALSE(scope::token_matches("", "")) << "an empty expected token opens nothing";
}

TEST(ScopeToken, FromEitherHeader) {
  EXPECT_EQ(scope::request_token("abc", ""), "abc");
  EXPECT_EQ(scope::request_token("", "Bearer xyz"), "xyz");
  EXPECT_EQ(scope::request_token("", "bearer xyz"), "xyz");
  EXPECT_EQ(scope::request_token("", "Basic xyz"), "");
  EXPECT_EQ(scope::request_token("", ""), "");
}

TEST(ScopeToken, FileIsMode0640EvenIfItWasOpen) {
  const std::string path = testing::TempDir() + "scope-token";
  { std::ofstream(path) << "old"; }
  chmod(path.c_str(), 0666);
  scope::write_token_file(path, "t0ken");
  struct stat st {};
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);
  EXPECT_EQ(test::file_text(path), "t0ken\n");
  unlink(path.c_str());
  EXPECT_THROW(scope::write_token_file("/nonexistent-dir/token", "t"), std::runtime_error);
}

TEST(ScopeListen, ParsesHostPortAndRefusesWildcards) {
  std::string error;
  const auto a = scope::parse_listen("127.0.0.1:8080", error);
  ASSERT_TRUE(a) << error;
  EXPECT_EQ(a->host, "127.0.0.1");
  EXPECT_EQ(a->port, 8080);
  const auto v6 = scope::parse_listen("[::1]:9000", error);
  ASSERT_TRUE(v6) << error;
  EXPECT_EQ(v6->host, "::1");
  for (const char* bad : {"8080", "127.0.0.1", "127.0.0.1:", "127.0.0.1:x", "127.0.0.1:70000",
                          "0.0.0.0:8080", "[::]:8080", ":8080", "::1:8080"}) {
    EXPECT_FALSE(scope::parse_listen(bad, error)) << bad;
    EXPECT_FALSE(error.empty()) << bad;
  }
  EXPECT_TRUE(scope::is_loopback("127.0.0.1"));
  EXPECT_TRUE(scope::is_loopback("localhost"));
  EXPECT_TRUE(scope::is_loopback("::1"));
  EXPECT_FALSE(scope::is_loopback("192.168.1.5"));
}

TEST(ScopeHost, OnlyTheListenAddressAndItsLoopbackName) {
  const auto allowed = scope::allowed_hosts({"127.0.0.1", 8080});
  EXPECT_TRUE(scope::host_allowed("127.0.0.1:8080", allowed));
  EXPECT_TRUE(scope::host_allowed("localhost:8080", allowed));
  EXPECT_TRUE(scope::host_allowed("LOCALHOST:8080", allowed));
  // DNS rebinding: the attacker's name resolves to 127.0.0.1, the browser sends that name.
  EXPECT_FALSE(scope::host_allowed("evil.example:8080", allowed));
  EXPECT_FALSE(scope::host_allowed("127.0.0.1:8081", allowed));
  EXPECT_FALSE(scope::host_allowed("127.0.0.1", allowed));
  EXPECT_FALSE(scope::host_allowed("", allowed));
  const auto lan = scope::allowed_hosts({"192.168.1.5", 8080});
  EXPECT_TRUE(scope::host_allowed("192.168.1.5:8080", lan));
  EXPECT_FALSE(scope::host_allowed("localhost:8080", lan));
  EXPECT_TRUE(scope::host_allowed("[::1]:8080", scope::allowed_hosts({"::1", 8080})));
}

TEST(ScopeOrigin, AbsentOrOurOwn) {
  const auto allowed = scope::allowed_hosts({"127.0.0.1", 8080});
  EXPECT_TRUE(scope::origin_allowed(std::nullopt, allowed));
  EXPECT_TRUE(scope::origin_allowed("http://127.0.0.1:8080", allowed));
  EXPECT_TRUE(scope::origin_allowed("http://localhost:8080", allowed));
  EXPECT_FALSE(scope::origin_allowed("http://evil.example", allowed));
  EXPECT_FALSE(scope::origin_allowed("https://127.0.0.1:8080", allowed));
  EXPECT_FALSE(scope::origin_allowed("null", allowed));
  EXPECT_FALSE(scope::origin_allowed("", allowed));
}

TEST(ScopeGuard, ReadsNeedTheHostControlsAlsoOriginAndToken) {
  const auto allowed = scope::allowed_hosts({"127.0.0.1", 8080});
  const std::string token = scope::new_token();
  using Facts = scope::RequestFacts;
  EXPECT_EQ(scope::request_refusal(Facts{"GET", "127.0.0.1:8080", {}, ""}, allowed, token),
            std::nullopt);
  EXPECT_NE(scope::request_refusal(Facts{"GET", "evil:8080", {}, ""}, allowed, token),
            std::nullopt);
  EXPECT_EQ(scope::request_refusal(Facts{"POST", "127.0.0.1:8080", {}, token}, allowed, token),
            std::nullopt);
  EXPECT_EQ(scope::request_refusal(Facts{"POST", "127.0.0.1:8080", "http://127.0.0.1:8080", token},
                                   allowed, token),
            std::nullopt);
  EXPECT_NE(scope::request_refusal(Facts{"POST", "127.0.0.1:8080", {}, ""}, allowed, token),
            std::nullopt);
  EXPECT_NE(scope::request_refusal(Facts{"POST", "127.0.0.1:8080", {}, "x"}, allowed, token),
            std::nullopt);
  EXPECT_NE(
      scope::request_refusal(Facts{"POST", "127.0.0.1:8080", "http://evil", token}, allowed, token),
      std::nullopt)
      << "a cross-site POST is refused even with the token";
  EXPECT_NE(scope::request_refusal(Facts{"POST", "evil:8080", {}, token}, allowed, token),
            std::nullopt);
  EXPECT_NE(scope::request_refusal(Facts{"PUT", "127.0.0.1:8080", {}, ""}, allowed, token),
            std::nullopt);
}

// A buffer of one column y1 = 0, 1, 2, ... every dt seconds.
std::unique_ptr<FrameBuffer> filled(std::size_t max_frames, double max_age_s, int frames,
                                    double dt) {
  auto b = std::make_unique<FrameBuffer>(max_frames, max_age_s);
  b->begin_session({"y1"});
  for (int i = 0; i < frames; ++i) b->push_frame(i * dt, {double(i)}, 0);
  return b;
}

TEST(ScopeFrames, SinceASequenceGivesWhatCameAfterOnce) {
  const auto buffer = filled(100, 60.0, 10, 0.01);
  FrameBuffer& b = *buffer;
  scope::FrameSlice all = b.since(0, 1000);
  ASSERT_EQ(all.frames.size(), 10u);
  EXPECT_EQ(all.last_seq, 10u);
  EXPECT_EQ(all.columns, std::vector<std::string>{"y1"});
  const scope::FrameSlice after = b.since(7, 1000);
  ASSERT_EQ(after.frames.size(), 3u);
  EXPECT_EQ(after.frames.front().seq, 8u);
  EXPECT_EQ(after.frames.front().values[0], 7.0);
  EXPECT_TRUE(b.since(all.last_seq, 1000).frames.empty());
  b.push_event(R"({"type":"state","from":"Running","to":"Stopping"})");
  b.push_frame(0.1, {10.0}, 2);
  const scope::FrameSlice next = b.since(all.last_seq, 1000);
  ASSERT_EQ(next.events.size(), 1u);
  EXPECT_EQ(next.events[0].seq, 11u);
  ASSERT_EQ(next.frames.size(), 1u);
  EXPECT_EQ(next.frames[0].seq, 12u);
  EXPECT_EQ(next.dropped, 2u);
}

TEST(ScopeFrames, BoundedByCountByAgeAndPerAnswer) {
  EXPECT_EQ(filled(50, 60.0, 200, 0.01)->frame_count(), 50u);
  const auto by_age = filled(100000, 1.0, 500, 0.01);  // 5 s of frames, 1 s kept
  EXPECT_EQ(by_age->frame_count(), 101u);
  const scope::FrameSlice newest = by_age->since(0, 10);
  ASSERT_EQ(newest.frames.size(), 10u) << "a page that fell behind gets the newest";
  EXPECT_EQ(newest.frames.back().seq, 500u);
  EXPECT_EQ(newest.last_seq, 500u);
}

TEST(ScopeFrames, ANewSessionForgetsTheOldStream) {
  const auto buffer = filled(100, 60.0, 5, 0.01);
  FrameBuffer& b = *buffer;
  const std::uint64_t before = b.since(0, 100).session;
  b.begin_session({"y1", "y2"});
  const scope::FrameSlice s = b.since(0, 100);
  EXPECT_EQ(s.session, before + 1);
  EXPECT_TRUE(s.frames.empty());
  b.push_frame(0.0, {1.0, 2.0}, 0);
  EXPECT_EQ(b.since(5, 100).frames.size(), 1u) << "sequence numbers go on across sessions";
}

class ScopeGains : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TempDir() + "scope-gains-" + std::to_string(getpid());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    config_ = dir_ + "/sim.yaml";
    std::ofstream(config_) << test::file_text(test::source_path("config/sim.yaml"));
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_, config_;
  static constexpr std::time_t kNoon = 1700000000;  // 2023-11-14 22:13:20 UTC
};

TEST_F(ScopeGains, PageGainsBecomeEntriesOfTheControllerInForce) {
  const auto gains = scope::gains_from_json(Json{{"Ko", {12.0, 10.0}}}, "synthetic-velocity");
  ASSERT_EQ(gains.size(), 1u);
  EXPECT_EQ(gains[0].section, "synthetic_velocity");
  EXPECT_EQ(gains[0].key, "Ko");
  EXPECT_EQ(gains[0].value(1), 10.0);
  EXPECT_THROW((void)scope::gains_from_json(Json{{"Kv", {1, 2}}}, "synthetic-velocity"),
               scope::GainsError);
  EXPECT_THROW((void)scope::gains_from_json(Json{{"Ko", {1}}}, "synthetic-velocity"),
               scope::GainsError);
  EXPECT_THROW((void)scope::gains_from_json(Json{{"Ko", {1, "2"}}}, "synthetic-velocity"),
               scope::GainsError);
  EXPECT_THROW((void)scope::gains_from_json(Json::object(), "synthetic-velocity"),
               scope::GainsError);
  EXPECT_THROW((void)scope::gains_from_json(Json{{"Ko", {1, 2}}}, "pid"), scope::GainsError);
}

TEST_F(ScopeGains, FileNamedByTimeBesideWithoutPilingSuffixes) {
  EXPECT_EQ(scope::gains_file_name("/etc/armctl/rig.yaml", "/d", kNoon),
            "/d/rig.gains-20231114-221320.yaml");
  EXPECT_EQ(scope::gains_file_name("/d/rig.gains-20231114-221320.yaml", "/d", kNoon + 60),
            "/d/rig.gains-20231114-221420.yaml");
  EXPECT_EQ(scope::directory_of("/etc/armctl/rig.yaml"), "/etc/armctl");
  EXPECT_EQ(scope::directory_of("rig.yaml"), ".");
}

TEST_F(ScopeGains, MergedIntoANewFileWithCommentsKept) {
  const auto gains = scope::gains_from_json(Json{{"Ko", {12.0, 10.0}}}, "synthetic-velocity");
  const std::string first = scope::write_merged_config(config_, gains, dir_, kNoon);
  EXPECT_EQ(first, dir_ + "/sim.gains-20231114-221320.yaml");
  const ConfigResult r = load_config(first);
  ASSERT_TRUE(r.config) << r.errors.front();
  EXPECT_EQ(r.config->controller.synthetic_velocity.ko, Vec2(12.0, 10.0));
  EXPECT_NE(test::file_text(first).find("# Kp' [V s/rad]"), std::string::npos);
  const std::string second = scope::write_merged_config(config_, gains, dir_, kNoon);
  EXPECT_EQ(second, dir_ + "/sim.gains-20231114-221320-2.yaml") << "never overwrites";
  EXPECT_EQ(test::file_text(config_), test::file_text(test::source_path("config/sim.yaml")))
      << "the file in force is never touched";
}

TEST_F(ScopeGains, AnInvalidGainIsRefusedWithTheValidatorsWordsAndNoFile) {
  const auto gains = scope::gains_from_json(Json{{"Ko", {-1.0, 6.0}}}, "synthetic-velocity");
  try {
    (void)scope::write_merged_config(config_, gains, dir_, kNoon);
    FAIL() << "a negative gain was merged";
  } catch (const scope::GainsError& e) {
    const std::string why = e.what();
    EXPECT_NE(why.find("Ko"), std::string::npos) << why;
    EXPECT_EQ(why.find("--merge-into"), std::string::npos) << why;
  }
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir_), {}), 1)
      << "nothing but the config in the directory";
}

TEST_F(ScopeGains, AnUnwritableDirectoryIsRefusedClearly) {
  const auto gains = scope::gains_from_json(Json{{"Ko", {9.0, 6.0}}}, "synthetic-velocity");
  try {
    (void)scope::write_merged_config(config_, gains, dir_ + "/missing", kNoon);
    FAIL() << "wrote into a missing directory";
  } catch (const scope::GainsError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot write the new configuration in"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(ScopeGains, ARelativeConfigFileIsRefusedNotReadFromHere) {
  // The daemon's relative name means its own working directory; here, another directory's
  // file of that name would be merged and applied.
  const auto gains = scope::gains_from_json(Json{{"Ko", {9.0, 6.0}}}, "synthetic-velocity");
  const std::filesystem::path before = std::filesystem::current_path();
  std::filesystem::current_path(dir_);
  try {
    (void)scope::write_merged_config("sim.yaml", gains, dir_, kNoon);
    std::filesystem::current_path(before);
    FAIL() << "merged into this directory's sim.yaml";
  } catch (const scope::GainsError& e) {
    std::filesystem::current_path(before);
    EXPECT_NE(std::string(e.what()).find("not an absolute path"), std::string::npos) << e.what();
  }
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir_), {}), 1) << "nothing written";
}

TEST(ScopeGuard, AGuardHeaderGivenTwiceIsRefused) {
  const auto allowed = scope::allowed_hosts({"127.0.0.1", 8080});
  const std::string token = scope::new_token();
  scope::RequestFacts facts{"GET", "127.0.0.1:8080", {}, token, {"Host"}};
  EXPECT_EQ(scope::request_refusal(facts, allowed, token), "more than one Host header");
  facts.method = "POST";
  facts.repeated = {"X-Armctl-Token"};
  EXPECT_NE(scope::request_refusal(facts, allowed, token), std::nullopt);
}

TEST(ScopeApply, ALostReloadReplyIsSettledByTheStatusNeverGuessed) {
  const std::string file = "/etc/armctl/rig.gains-20231114-221320.yaml";
  const Json shows_it{{"config_file", file}, {"config_hash", "abc"}, {"config_version", 2}};
  const scope::ApplyOutcome applied = scope::outcome_without_reply(file, "timed out", &shows_it);
  EXPECT_TRUE(applied.reply.value("ok", false));
  EXPECT_NE(applied.reply.value("message", "").find("applied config abc"), std::string::npos);
  EXPECT_TRUE(applied.keep_file) << "the file in force is never removed";
  const Json shows_other{{"config_file", "/etc/armctl/rig.yaml"}};
  const scope::ApplyOutcome refused = scope::outcome_without_reply(file, "closed", &shows_other);
  EXPECT_FALSE(refused.reply.value("ok", true));
  EXPECT_FALSE(refused.keep_file);
  const scope::ApplyOutcome unknown = scope::outcome_without_reply(file, "closed", nullptr);
  EXPECT_FALSE(unknown.reply.value("ok", true));
  EXPECT_NE(unknown.reply.value("error", "").find("not known"), std::string::npos);
  EXPECT_TRUE(unknown.keep_file) << "it may be the one in force";
}

TEST(ScopeRequest, ABodyWithAKeyTwiceOrASinceThatIsNoNumberIsRefused) {
  std::string why;
  EXPECT_TRUE(scope::request_object(R"({"gains": {"Ko": [1, 2], "Kp": [1, 2]}})", why)) << why;
  EXPECT_FALSE(scope::request_object(R"({"gains": {"Ko": [1, 2], "Ko": [3, 4]}})", why));
  EXPECT_NE(why.find("'Ko'"), std::string::npos) << why;
  EXPECT_FALSE(scope::request_object(R"({"cmd": "stop", "cmd": "start"})", why));
  EXPECT_TRUE(scope::request_object(R"({"a": {"k": 1}, "b": {"k": 2}})", why))
      << "the same key in two objects is two keys";
  EXPECT_FALSE(scope::request_object("[1]", why));
  std::uint64_t seq = 7;
  EXPECT_TRUE(scope::parse_sequence("18446744073709551615", seq));
  EXPECT_EQ(seq, UINT64_MAX);
  for (const char* bad : {"-1", "+1", " 1", "", "18446744073709551616", "1x"}) {
    EXPECT_FALSE(scope::parse_sequence(bad, seq)) << bad;
  }
}

}  // namespace
}  // namespace armctl
