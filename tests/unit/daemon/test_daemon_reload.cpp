// A live reload's decision (daemon/reload.h) against a real core on the sim HAL, the loop's
// ticks run by the test: an invalid file or a restart-only change keeps the running
// configuration and returns the error; a valid one is handed over and in force afterwards.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "daemon/reload.h"
#include "hal/sim/sim_plant.h"
#include "support/test_support.h"

namespace armctl {
namespace daemon_reload_test {

std::string shipped_sim_text() { return test::file_text(test::source_path("config/sim.yaml")); }

// The shipped text with one line's value replaced ("  Ki: [8.0, 8.0]" -> with).
std::string with_line(std::string text, const std::string& starts, const std::string& with) {
  const auto at = text.find(starts);
  EXPECT_NE(at, std::string::npos) << starts;
  const auto end = text.find('\n', at);
  return text.replace(at, end - at, with);
}

// A trajectory file: the lemniscate of config/trajectories/, endless.
constexpr const char* kFigureEight =
    "trajectory:\n  kind: lemniscate\n  lemniscate: {centre_m: [0.11, 0.11], width_m: 0.08, "
    "height_m: 0.04, period_s: 4}\n";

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
  // The figure-eight file written and read as `armctl start --trajectory` has the daemon read it.
  TrajectoryOverride figure_eight_override() {
    const std::string path = write("fig8.yaml", kFigureEight);
    std::string error;
    std::optional<TrajectoryOverride> t = read_trajectory_override(path, error);
    EXPECT_TRUE(t) << error;
    return t.value_or(TrajectoryOverride{path, ""});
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

TEST_F(DaemonReloadTest, ARelativeFileIsInForceUnderItsAbsolutePath) {
  // Status's config_file is read by clients in other directories: never a relative name.
  ConfigSlot slot(running_);
  (void)write("gains.yaml", with_line(shipped_sim_text(), "    Ki:", "    Ki: [12.0, 4.0]"));
  const std::filesystem::path before = std::filesystem::current_path();
  std::filesystem::current_path(dir_);
  const std::string reply = slot.reload("./gains.yaml", *core_, ticking_hooks());
  std::filesystem::current_path(before);
  EXPECT_EQ(reply.rfind("{\"ok\":true", 0), 0u) << reply;
  EXPECT_EQ(slot.active().source_path, dir_ + "/gains.yaml");
}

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

// The shipped text with its trajectory section (from "trajectory:" to the next blank line)
// replaced by `section`.
std::string with_trajectory(std::string text, const std::string& section) {
  const auto at = text.find("\ntrajectory:");
  EXPECT_NE(at, std::string::npos);
  const auto end = text.find("\n\n", at + 1);
  return text.replace(at + 1, end - at - 1, section);
}

// One infeasible trajectory per limit the feasibility check guards (config/feasibility.h), with
// the limits it is checked against: each is refused naming the quantity and the limit.
struct Infeasible {
  const char* what;
  const char* trajectory;  // a trajectory: section
  const char* limits;      // lines for the limits: section's end ("" = the shipped limits)
  const char* expect;      // in the error
};
const Infeasible kInfeasible[] = {
    {"out of reach",
     "trajectory:\n  kind: waypoints\n  waypoints: {points_m: [[0.30, 0.05], [0.15, 0.05]], "
     "mode: minimum_jerk, max_speed_mps: 0.1, max_accel_mps2: 0.5}",
     "", "is out of reach (the links reach 0.2450 m)"},
    {"outside the workspace",
     "trajectory:\n  kind: waypoints\n  waypoints: {points_m: [[0.15, 0.05], [0.24, 0.03]], "
     "mode: minimum_jerk, max_speed_mps: 0.1, max_accel_mps2: 0.5}",
     "", "is outside limits.workspace (workspace_r_max_m = 0.2400 m)"},
    {"through the singularity",
     "trajectory:\n  kind: waypoints\n  waypoints: {points_m: [[0.15, 0.05], [0.05, 0.033]], "
     "mode: minimum_jerk, max_speed_mps: 0.1, max_accel_mps2: 0.5}",
     "  det_j_min_m2: 0.008", "is below limits.det_j_min_m2 = 0.008 m^2"},
    {"over a joint limit",
     "trajectory:\n  kind: waypoints\n  waypoints: {points_m: [[0.15, 0.05], [0.05, 0.033]], "
     "mode: minimum_jerk, max_speed_mps: 0.1, max_accel_mps2: 0.5}",
     "  q_max_deg: [180, 120]", "joint 2 angle"},
    {"too fast",
     "trajectory:\n  kind: lemniscate\n  lemniscate: {centre_m: [0.11, 0.11], width_m: 0.08, "
     "height_m: 0.04, period_s: 0.1}",
     "", "at t = 0.000 s joint 2 speed 37.7 rad/s exceeds limits.max_joint_speed_rad_s = 30 rad/s"},
    {"saturating",
     "trajectory:\n  kind: lemniscate\n  lemniscate: {centre_m: [0.11, 0.11], width_m: 0.08, "
     "height_m: 0.04, period_s: 0.3}",
     "",
     "joint 1 needs 9.32 V by the model's inverse dynamics, over limits.feedforward_share of "
     "limits.u_max_V = 9 V"},
};

// The shipped text with the case's trajectory and limits (a limit the file does not set is
// added to its limits: section).
std::string infeasible_text(const Infeasible& c) {
  std::string text = with_trajectory(shipped_sim_text(), c.trajectory);
  if (*c.limits != '\0') {
    const std::string line = c.limits;
    const std::string key = line.substr(0, line.find(':') + 1);
    if (text.find("\n" + key) != std::string::npos) return with_line(text, key, line);
    const auto at = text.find("\nlimits:\n");
    EXPECT_NE(at, std::string::npos);
    text.insert(at + 9, line + "\n");
  }
  return text;
}

// The first sample past a limit only grazes it: the refusal also gives the worst.
TEST(TrajectoryRefusals, ARefusalGivesTheWorstValueOfItsKindAndWhen) {
  const ConfigResult r = parse_config(infeasible_text(kInfeasible[3]), "sim.yaml");
  ASSERT_FALSE(r.config);
  const std::string& e = r.errors.front();
  // The waypoint at |y| = 0.06 m folds joint 2 to 152.56 deg (law of cosines), at rest there.
  EXPECT_NE(e.find("joint 2 angle 120."), std::string::npos) << e;
  EXPECT_NE(e.find("is beyond limits.q_max_deg = 120 deg (worst 152.6 deg at t = "),
            std::string::npos)
      << e;
}

TEST(TrajectoryRefusals, EachInfeasibleTrajectoryIsRefusedAtCheckConfigNamingTheLimit) {
  for (const Infeasible& c : kInfeasible) {
    const ConfigResult r = parse_config(infeasible_text(c), "sim.yaml");
    ASSERT_FALSE(r.config) << c.what << ": accepted";
    ASSERT_EQ(r.errors.size(), 1u) << c.what << ": " << test::joined(r.errors);
    EXPECT_EQ(r.errors[0].rfind("sim.yaml:", 0), 0u) << r.errors[0];
    EXPECT_NE(r.errors[0].find(": trajectory: at t = "), std::string::npos) << r.errors[0];
    EXPECT_NE(r.errors[0].find(c.expect), std::string::npos) << c.what << ": " << r.errors[0];
  }
}

TEST_F(DaemonReloadTest, EachInfeasibleTrajectoryIsRefusedAtReloadAndChangesNothing) {
  ConfigSlot slot(running_);
  for (const Infeasible& c : kInfeasible) {
    const std::string file = write("infeasible.yaml", infeasible_text(c));
    const std::string reply = slot.reload(file, *core_, ticking_hooks());
    EXPECT_EQ(reply.rfind("{\"ok\":false,\"error\":\"" + file + ":", 0), 0u) << reply;
    EXPECT_NE(reply.find(c.expect), std::string::npos) << c.what << ": " << reply;
    EXPECT_EQ(&slot.active(), running_.get()) << c.what;
    EXPECT_EQ(core_->config_version(), 1u) << c.what;
  }
  // In Ready, where a new trajectory is allowed: only feasibility refused them. The loop never
  // saw any of them.
  run_ticks(2);
  EXPECT_EQ(core_->state(), LoopState::kReady);
  EXPECT_EQ(slot.active().trajectory.kind, TrajectoryKind::kCircle);
}

TEST_F(DaemonReloadTest, StartTrajectoryIsInForceAcrossReloadsUntilTheConfigsOwnIsAsked) {
  // start --trajectory in Ready: the file's section replaces the configuration's circle.
  ASSERT_EQ(core_->state(), LoopState::kReady);
  ConfigSlot slot(running_);
  const TrajectoryOverride t = figure_eight_override();
  const std::string& fig8 = t.path;
  ASSERT_EQ(slot.set_trajectory(&t, *core_, ticking_hooks()), std::nullopt);
  EXPECT_EQ(slot.active().trajectory.kind, TrajectoryKind::kLemniscate);
  EXPECT_EQ(slot.active().trajectory_source, fig8);
  EXPECT_EQ(slot.active().source_path, running_->source_path) << "the config file is the same";
  EXPECT_NE(slot.active().hash, running_->hash) << "the hash covers the trajectory file too";
  EXPECT_EQ(core_->config_version(), 2u);
  // A reload (new gains) keeps the started trajectory; the file's own circle is not run.
  const std::string gains =
      write("gains.yaml", with_line(shipped_sim_text(), "    Ki:", "    Ki: [12.0, 4.0]"));
  const std::string reply = slot.reload(gains, *core_, ticking_hooks());
  ASSERT_EQ(reply.rfind("{\"ok\":true", 0), 0u) << reply;
  EXPECT_DOUBLE_EQ(slot.active().controller.synthetic_velocity.ki(0), 12.0);
  EXPECT_EQ(slot.active().trajectory.kind, TrajectoryKind::kLemniscate);
  EXPECT_EQ(slot.active().trajectory_source, fig8);
  // start --config-trajectory: the configuration file's own again, the new gains kept.
  ASSERT_EQ(slot.set_trajectory(nullptr, *core_, ticking_hooks()), std::nullopt);
  EXPECT_EQ(slot.active().trajectory.kind, TrajectoryKind::kCircle);
  EXPECT_EQ(slot.active().trajectory_source, "");
  EXPECT_DOUBLE_EQ(slot.active().controller.synthetic_velocity.ki(0), 12.0);
  EXPECT_EQ(slot.active().hash, fnv1a_hex(slot.active().text));
}

TEST_F(DaemonReloadTest, AStartTrajectoryFileIsValidatedLikeAReloadAndNamedInItsErrors) {
  ASSERT_EQ(core_->state(), LoopState::kReady);
  ConfigSlot slot(running_);
  const auto refused = [&](const std::string& name, const std::string& text) {
    const std::string path = write(name, text);
    std::string error;
    const std::optional<TrajectoryOverride> t = read_trajectory_override(path, error);
    EXPECT_TRUE(t) << error;
    const std::optional<std::string> reply = slot.set_trajectory(&*t, *core_, ticking_hooks());
    EXPECT_TRUE(reply) << name << ": accepted";
    EXPECT_EQ(&slot.active(), running_.get()) << name;
    return std::make_pair(path, reply.value_or(""));
  };
  // Another section than trajectory: a trajectory file changes nothing else.
  auto [gains, r1] = refused("gains.yaml", "controller: {synthetic_velocity: {Ki: [1, 1]}}\n");
  EXPECT_NE(r1.find(gains + ":1:1: controller: unknown key (known keys: trajectory)"),
            std::string::npos)
      << r1;
  // An unknown kind, at its line and column in the trajectory file.
  auto [kind, r2] = refused("kind.yaml", "trajectory:\n  kind: spiral\n");
  EXPECT_NE(r2.find(kind + ":2:9: trajectory.kind:"), std::string::npos) << r2;
  // Infeasible against the configuration's limits: named in the trajectory file.
  auto [far, r3] = refused("far.yaml", std::string(kInfeasible[0].trajectory) + "\n");
  EXPECT_NE(r3.find(far + ":"), std::string::npos) << r3;
  EXPECT_NE(r3.find("is out of reach"), std::string::npos) << r3;
  EXPECT_EQ(core_->config_version(), 1u);
}

TEST_F(DaemonReloadTest, ANewTrajectoryWhileTheArmMovesIsRefused) {
  core_->command(Command::kStart);
  run_ticks(5);
  ASSERT_EQ(core_->state(), LoopState::kRunning);
  ConfigSlot slot(running_);
  const TrajectoryOverride t = figure_eight_override();
  const std::optional<std::string> reply = slot.set_trajectory(&t, *core_, ticking_hooks());
  ASSERT_TRUE(reply);
  EXPECT_NE(reply->find("while the arm moves"), std::string::npos) << *reply;
  EXPECT_EQ(&slot.active(), running_.get());
}

// A gain step beyond limits.max_gain_step_factor while the arm moves is refused naming the
// gain, both values and the factor, and the gains in force are kept; --force applies it.
TEST_F(DaemonReloadTest, AGainStepOverTheFactorWhileRunningIsRefusedUnlessForced) {
  core_->command(Command::kStart);
  run_ticks(5);
  ASSERT_EQ(core_->state(), LoopState::kRunning);
  ConfigSlot slot(running_);
  const std::string tenfold =
      write("tenfold.yaml", with_line(shipped_sim_text(), "    Kp:", "    Kp: [8.0, 0.8]"));
  const std::string reply = slot.reload(tenfold, *core_, ticking_hooks());
  EXPECT_EQ(reply.rfind("{\"ok\":false", 0), 0u) << reply;
  EXPECT_NE(reply.find("controller.synthetic_velocity.Kp joint 1: 0.8 -> 8 V s/rad is a step of "
                       "10x, over limits.max_gain_step_factor = 4 while the arm moves"),
            std::string::npos)
      << reply;
  EXPECT_NE(reply.find("--force"), std::string::npos) << reply;
  EXPECT_EQ(&slot.active(), running_.get()) << "the running configuration is kept";
  EXPECT_EQ(core_->config_version(), 1u);
  const std::string forced = slot.reload(tenfold, *core_, ticking_hooks(), true);
  EXPECT_EQ(forced.rfind("{\"ok\":true", 0), 0u) << forced;
  EXPECT_DOUBLE_EQ(slot.active().controller.synthetic_velocity.kp(0), 8.0);
}

TEST_F(DaemonReloadTest, InReadyAGainMayStepFreelyWithinItsRange) {
  ASSERT_EQ(core_->state(), LoopState::kReady);
  ConfigSlot slot(running_);
  const std::string tenfold =
      write("tenfold.yaml", with_line(shipped_sim_text(), "    Kp:", "    Kp: [8.0, 0.8]"));
  const std::string reply = slot.reload(tenfold, *core_, ticking_hooks());
  EXPECT_EQ(reply.rfind("{\"ok\":true", 0), 0u) << reply;
}

// The attack: Kp = Ki = 1e6 live while Running. Refused even forced, the gains in force kept
// (and so is an in-range gain the loop cannot run stably).
TEST_F(DaemonReloadTest, AnOutOfRangeOrUnstableGainIsRefusedWhileRunningEvenForced) {
  core_->command(Command::kStart);
  run_ticks(5);
  ASSERT_EQ(core_->state(), LoopState::kRunning);
  ConfigSlot slot(running_);
  const std::string million = write(
      "million.yaml", with_line(with_line(shipped_sim_text(), "    Kp:", "    Kp: [1e6, 1e6]"),
                                "    Ki:", "    Ki: [1e6, 1e6]"));
  const std::string reply = slot.reload(million, *core_, ticking_hooks(), true);
  EXPECT_EQ(reply.rfind("{\"ok\":false", 0), 0u) << reply;
  EXPECT_NE(reply.find("controller.synthetic_velocity.Kp: expected 2 positive numbers up to 100"),
            std::string::npos)
      << reply;
  EXPECT_NE(reply.find("controller.synthetic_velocity.Ki: expected 2 positive numbers up to "
                       "10000"),
            std::string::npos)
      << reply;
  const std::string unstable =
      write("unstable.yaml", with_line(shipped_sim_text(), "    Kp:", "    Kp: [0.8, 80]"));
  const std::string r2 = slot.reload(unstable, *core_, ticking_hooks(), true);
  EXPECT_NE(r2.find("controller.synthetic_velocity.Kp: joint 2: 80 V s/rad makes the loop "
                    "unstable"),
            std::string::npos)
      << r2;
  EXPECT_EQ(&slot.active(), running_.get());
  EXPECT_EQ(core_->config_version(), 1u);
  run_ticks(5);
  EXPECT_EQ(core_->state(), LoopState::kRunning);
}

}  // namespace daemon_reload_test
}  // namespace armctl
