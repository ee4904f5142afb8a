// A live reload's decision (daemon/reload.h) against a real core on the sim HAL, the loop's
// ticks run by the test: an invalid file or a restart-only change keeps the running
// configuration and returns the error; a valid one is handed over and in force afterwards.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "daemon/reload.h"
#include "hal/sim/sim_plant.h"
#include "support/test_support.h"

namespace armctl {
namespace daemon_reload_test {

std::string shipped_sim_text() {
  std::ifstream in(test::source_path("config/sim.yaml"));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The shipped text with one line's value replaced ("  Ki: [8.0, 8.0]" -> with).
std::string with_line(std::string text, const std::string& starts, const std::string& with) {
  const auto at = text.find(starts);
  EXPECT_NE(at, std::string::npos) << starts;
  const auto end = text.find('\n', at);
  return text.replace(at, end - at, with);
}

class DaemonReloadTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/armctl-reload-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    running_ = test::shipped_sim_config();
    ASSERT_TRUE(running_);
    hal_ = std::make_unique<SimHal>(sim_plant_params(running_->plant, running_->loop.period_s));
    core_ = std::make_unique<ControlCore>(*running_, *hal_);
    core_->prime();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    std::string path = dir_ + "/" + name;
    std::ofstream(path) << text;
    return path;
  }
  void run_ticks(int n) {
    for (int i = 0; i < n; ++i) core_->tick(k_++, rec_);
  }
  // The loop's part, played by the test: each wait runs a tick until what was handed over
  // is taken.
  ReloadHooks ticking_hooks() {
    return {[this] { return rec_.tick; },
            [this](const std::function<bool()>& taken) {
              for (int i = 0; i < 10 && !taken(); ++i) run_ticks(1);
              return taken();
            },
            [this](const std::string& old_path) { file_changes_.push_back(old_path); }};
  }

  std::string dir_;
  std::shared_ptr<const Config> running_;
  std::unique_ptr<SimHal> hal_;
  std::unique_ptr<ControlCore> core_;
  std::uint64_t k_ = 0;
  TickRecord rec_;
  std::vector<std::string> file_changes_;
};

TEST_F(DaemonReloadTest, InvalidFileKeepsTheRunningConfigAndReturnsTheError) {
  ConfigSlot slot(running_);
  const std::string bad =
      write("bad.yaml", with_line(shipped_sim_text(), "    Ki:", "    Ki: [8.0, banana]"));
  const std::string reply = slot.reload(bad, *core_, ticking_hooks());
  EXPECT_EQ(reply.rfind("{\"ok\":false,\"error\":\"" + bad + ":", 0), 0u) << reply;
  EXPECT_NE(reply.find("\"errors\":[\""), std::string::npos) << reply;
  EXPECT_NE(reply.find("controller.synthetic_velocity.Ki"), std::string::npos) << reply;
  EXPECT_EQ(&slot.active(), running_.get()) << "the running configuration is kept";
  EXPECT_FALSE(slot.pending());
  EXPECT_EQ(core_->config_version(), 1u);
  EXPECT_TRUE(file_changes_.empty());
}

TEST_F(DaemonReloadTest, RestartOnlyChangeWhileRunningIsRefusedNamingTheKey) {
  core_->command(Command::kStart);
  run_ticks(5);
  ASSERT_EQ(core_->state(), LoopState::kRunning);
  ConfigSlot slot(running_);
  const std::string slower =
      write("slower.yaml", with_line(shipped_sim_text(), "  period_s:", "  period_s: 0.002"));
  const std::string reply = slot.reload(slower, *core_, ticking_hooks());
  EXPECT_EQ(reply.rfind("{\"ok\":false", 0), 0u) << reply;
  EXPECT_NE(reply.find(slower + ": "), std::string::npos) << reply;
  EXPECT_NE(reply.find("loop.period_s"), std::string::npos) << reply;
  EXPECT_EQ(&slot.active(), running_.get());
  EXPECT_EQ(core_->config_version(), 1u);
}

TEST_F(DaemonReloadTest, ValidFileIsHandedOverAndInForceFromTheTickThatTookIt) {
  core_->command(Command::kStart);
  run_ticks(5);
  ConfigSlot slot(running_);
  const std::string gains =
      write("gains.yaml", with_line(shipped_sim_text(), "    Ki:", "    Ki: [12.0, 4.0]"));
  const std::string reply = slot.reload(gains, *core_, ticking_hooks());
  EXPECT_EQ(reply.rfind("{\"ok\":true,\"message\":\"applied config ", 0), 0u) << reply;
  EXPECT_NE(reply.find("\"config_version\":2"), std::string::npos) << reply;
  EXPECT_NE(reply.find("\"ticks_after_validation\":1"), std::string::npos) << reply;
  EXPECT_EQ(core_->config_version(), 2u);
  EXPECT_FALSE(slot.pending());
  EXPECT_NE(&slot.active(), running_.get());
  EXPECT_EQ(slot.active().source_path, gains);
  EXPECT_DOUBLE_EQ(slot.active().controller.synthetic_velocity.ki(0), 12.0);
  EXPECT_NE(reply.find("\"config_hash\":\"" + slot.active().hash + "\""), std::string::npos);
  // Another file than the one in force: the daemon is told, with the old path.
  ASSERT_EQ(file_changes_.size(), 1u);
  EXPECT_EQ(file_changes_[0], running_->source_path);
}

TEST_F(DaemonReloadTest, LoopThatDoesNotTakeItInTimeLeavesItPending) {
  ConfigSlot slot(running_);
  const std::string gains =
      write("gains.yaml", with_line(shipped_sim_text(), "    Ki:", "    Ki: [12.0, 4.0]"));
  ReloadHooks stalled = ticking_hooks();
  stalled.wait_for_loop = [](const std::function<bool()>& taken) { return taken(); };
  const std::string reply = slot.reload(gains, *core_, stalled);
  EXPECT_NE(reply.find("did not take the new configuration in time"), std::string::npos) << reply;
  EXPECT_TRUE(slot.pending());
  EXPECT_EQ(&slot.active(), running_.get());
  // A second reload meanwhile is refused; once the loop ticks, finish() puts it in force.
  EXPECT_NE(slot.reload(gains, *core_, stalled).find("still being applied"), std::string::npos);
  run_ticks(1);
  slot.finish(*core_);
  EXPECT_FALSE(slot.pending());
  EXPECT_EQ(slot.active().source_path, gains);
}

}  // namespace daemon_reload_test
}  // namespace armctl
