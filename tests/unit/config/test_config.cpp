// The YAML loader: the shipped files load, and every class of mistake is reported as
// "file:line:col: key.path: expected ..., got ..." (line and column 1-based), all of them at once.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "config/config.h"
#include "support/test_support.h"

namespace armctl {
namespace {

using test::joined;

std::string source(const std::string& rel) { return std::string(ARMCTL_SOURCE_DIR) + "/" + rel; }

// Parses an inline document named "sim.yaml" and expects exactly one error.
std::string single_error(const std::string& text) {
  const ConfigResult r = parse_config(text, "sim.yaml");
  EXPECT_FALSE(r.config) << "accepted:\n" << text;
  EXPECT_EQ(r.errors.size(), 1u) << joined(r.errors);
  return r.errors.empty() ? std::string() : r.errors.front();
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

TEST(ConfigLoopCpu, AutoANumberOrMinusOne) {
  const auto cpu_of = [](const std::string& text) {
    const ConfigResult r = parse_config(text, "sim.yaml");
    EXPECT_TRUE(r.config) << joined(r.errors);
    return r.config ? r.config->loop.cpu : -100;
  };
  EXPECT_EQ(cpu_of("loop: {cpu: auto}\n"), LoopConfig::kCpuAuto);
  EXPECT_EQ(cpu_of("loop: {cpu: 1}\n"), 1);
  EXPECT_EQ(cpu_of("loop: {cpu: -1}\n"), -1);
  EXPECT_EQ(cpu_of("loop: {period_s: 0.001}\n"), LoopConfig::kCpuAuto) << "auto is the default";
  EXPECT_EQ(single_error("loop: {cpu: automatic}\n"),
            "sim.yaml:1:13: loop.cpu: expected auto, a CPU index, or -1 for no pinning, got "
            "automatic");
}

// --- The shipped files -------------------------------------------------------------------------

TEST(ConfigShipped, SimYamlLoads) {
  const ConfigResult r = load_config(source("config/sim.yaml"));
  ASSERT_TRUE(r.errors.empty()) << joined(r.errors);
  ASSERT_TRUE(r.config);
  const Config& c = *r.config;
  EXPECT_EQ(c.hal.backend, HalBackend::kSim);
  EXPECT_DOUBLE_EQ(c.loop.period_s, 1e-3);
  EXPECT_TRUE(c.run.autostart);
  EXPECT_EQ(c.model.theta, kPaperTheta);
  EXPECT_EQ(c.plant.theta, kPaperTheta);  // defaults to the model's
  EXPECT_EQ(c.plant.counts_per_rev, 2000);
  EXPECT_EQ(c.plant.substeps, 10);
  EXPECT_EQ(c.controller.type, ControllerKind::kSyntheticVelocity);
  EXPECT_EQ(c.controller.synthetic_velocity.a, Vec2(500.0, 500.0));
  EXPECT_EQ(c.controller.synthetic_velocity.ko, Vec2(8.0, 6.0));
  EXPECT_EQ(c.controller.inverse_dynamics.kp, Vec2(100.0, 100.0));
  EXPECT_EQ(c.trajectory.centre_m, Vec2(0.1061, 0.1061));
  EXPECT_EQ(c.socket.mode, 0660u);
  EXPECT_EQ(c.telemetry.max_mb, 1024);
  EXPECT_EQ(c.loop.cpu, LoopConfig::kCpuAuto) << "the shipped bench config gives the loop a CPU";
  EXPECT_EQ(c.telemetry.keep, 3);
  EXPECT_EQ(c.source_path, source("config/sim.yaml"));
  EXPECT_EQ(c.hash, fnv1a_hex(test::file_text(source("config/sim.yaml"))));
}

TEST(ConfigShipped, RigYamlLoads) {
  const ConfigResult r = load_config(source("config/rig.yaml"));
  ASSERT_TRUE(r.errors.empty()) << joined(r.errors);
  ASSERT_TRUE(r.config);
  const Config& c = *r.config;
  EXPECT_EQ(c.hal.backend, HalBackend::kComedi);
  EXPECT_EQ(c.loop.realtime, RealtimePolicy::kEnforce);
  EXPECT_FALSE(c.run.autostart);
  EXPECT_EQ(c.hal.comedi.board, ComediBoard::kS626);
  EXPECT_EQ(c.hal.comedi.encoders[1].subdevice, 5);
  EXPECT_EQ(c.hal.comedi.encoders[1].channel, 1);
  EXPECT_EQ(c.hal.comedi.encoder_counts_per_rev[0], 2000);
  EXPECT_EQ(c.hal.comedi.dacs[0].subdevice, 1);
  EXPECT_EQ(c.socket.group, "armctl");
  EXPECT_EQ(c.telemetry.path, "/var/lib/armctl/telemetry.csv");
}

TEST(ConfigShipped, EmptyMappingGivesTheDefaults) {
  const ConfigResult r = parse_config("loop: {}\n", "x.yaml");
  ASSERT_TRUE(r.config) << joined(r.errors);
  EXPECT_EQ(r.config->controller.synthetic_velocity.kp, Vec2(0.8, 0.8));
  EXPECT_EQ(r.config->plant.q0_deg, Vec2(45.0, 90.0));
}

TEST(ConfigShipped, Fnv1aKnownVectors) {
  EXPECT_EQ(fnv1a_hex(""), "cbf29ce484222325");
  EXPECT_EQ(fnv1a_hex("a"), "af63dc4c8601ec8c");
}

// --- One class of error at a time, exact positions ---------------------------------------------

TEST(ConfigErrors, UnknownKeyTypo) {
  EXPECT_EQ(single_error("controller:\n"
                         "  synthetic_velocity:\n"
                         "    Kpp: [1, 1]\n"),
            "sim.yaml:3:5: controller.synthetic_velocity.Kpp: unknown key (known keys: A, Ki, Ko, "
            "Kp)");
  // At the top level the key path is the key itself.
  EXPECT_TRUE(starts_with(
      single_error("loop: {}\ncontrller:\n  type: inverse-dynamics\n"),
      "sim.yaml:2:1: contrller: unknown key (known keys: approach, blackbox, controller,"));
}

TEST(ConfigErrors, WrongType) {
  EXPECT_EQ(single_error("loop:\n  period_s: fast\n"),
            "sim.yaml:2:13: loop.period_s: expected a period in [1e-5, 0.1] s, got fast");
  EXPECT_EQ(single_error("loop: [1, 2]\n"), "sim.yaml:1:7: loop: expected a mapping, got [1, 2]");
  EXPECT_EQ(single_error("run:\n  autostart: maybe\n"),
            "sim.yaml:2:14: run.autostart: expected true or false, got maybe");
  EXPECT_EQ(single_error("plant:\n  substeps: 2.5\n"),
            "sim.yaml:2:13: plant.substeps: expected an integer 1..1000, got 2.5");
  EXPECT_EQ(single_error("telemetry:\n  path: [a]\n"),
            "sim.yaml:2:9: telemetry.path: expected a string, got [a]");
  EXPECT_EQ(single_error("controller:\n  type: pid\n"),
            "sim.yaml:2:9: controller.type: expected one of synthetic-velocity | "
            "inverse-dynamics, got pid");
  EXPECT_EQ(single_error("loop:\n  period_s: .nan\n"),
            "sim.yaml:2:13: loop.period_s: expected a period in [1e-5, 0.1] s, got .nan");
}

TEST(ConfigErrors, WrongSizeOrSign) {
  EXPECT_EQ(single_error("controller:\n"
                         "  synthetic_velocity:\n"
                         "    Kp: [-1, 0.8]\n"),
            "sim.yaml:3:9: controller.synthetic_velocity.Kp: expected 2 positive numbers "
            "up to 100 [V s/rad], got [-1, 0.8]");
  EXPECT_EQ(single_error("controller:\n"
                         "  synthetic_velocity:\n"
                         "    Kp: [1, 2, 3]\n"),
            "sim.yaml:3:9: controller.synthetic_velocity.Kp: expected 2 positive numbers "
            "up to 100 [V s/rad], got [1, 2, 3]");
  EXPECT_EQ(
      single_error("controller:\n  inverse_dynamics:\n    Kv: 20\n"),
      "sim.yaml:3:9: controller.inverse_dynamics.Kv: expected 2 positive numbers up to 2000 [1/s], "
      "got 20");
  EXPECT_TRUE(starts_with(single_error("model:\n  theta: [1, 2]\n"),
                          "sim.yaml:2:10: model.theta: expected 12 positive numbers"));
  EXPECT_EQ(single_error("telemetry:\n  max_mb: -1\n"),
            "sim.yaml:2:11: telemetry.max_mb: expected a size in MiB, 0..1048576 (0: no limit), "
            "got -1");
  EXPECT_EQ(single_error("telemetry:\n  keep: 0\n"),
            "sim.yaml:2:9: telemetry.keep: expected a number of files, 1..100, got 0");
}

TEST(ConfigErrors, WrongValueInTheShippedFileIsReportedAtItsLine) {
  // The brief's example in the real file: the position is that of the value in sim.yaml.
  std::string text = test::file_text(source("config/sim.yaml"));
  const std::string good = "    Kp: [0.8, 0.8]";
  const std::size_t at = text.find(good);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, good.size(), "    Kp: [-1, 0.8]");
  const int line = 1 + static_cast<int>(std::count(
                           text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
  EXPECT_EQ(single_error(text), "sim.yaml:" + std::to_string(line) +
                                    ":9: controller.synthetic_velocity.Kp: expected 2 positive "
                                    "numbers up to 100 [V s/rad], got [-1, 0.8]");
}

TEST(ConfigErrors, FilterUnstableWhenATReachesTwo) {
  // Forward Euler x[k+1] = (1 - aT) x[k] + ...: stable only for 0 < aT < 2.
  EXPECT_EQ(single_error("controller:\n  synthetic_velocity:\n    A: [2000, 500]\n"),
            "sim.yaml:3:8: controller.synthetic_velocity.A: expected 2 numbers a with 0 < a T < 2, "
            "i.e. 0 < a < 2000 [1/s], got [2000, 500]");
  EXPECT_TRUE(parse_config("controller:\n  synthetic_velocity:\n    A: [1999, 500]\n", "s").config);
  // The bound follows loop.period_s.
  EXPECT_EQ(single_error("loop:\n"
                         "  period_s: 0.005\n"
                         "controller:\n"
                         "  synthetic_velocity:\n"
                         "    A: [300, 500]\n"),
            "sim.yaml:5:8: controller.synthetic_velocity.A: expected 2 numbers a with 0 < a T < 2, "
            "i.e. 0 < a < 400 [1/s], got [300, 500]");
}

TEST(ConfigErrors, CircleOutsideReach) {
  EXPECT_EQ(single_error("trajectory:\n  radius_m: 0.12\n"),
            "sim.yaml:2:3: trajectory: the circle spans |y| in [0.0300, 0.2700] m, outside the "
            "reach [0.0150, 0.2450] m");
  EXPECT_EQ(single_error("trajectory:\n  centre_m: [0.3, 0.3]\n"),
            "sim.yaml:2:3: trajectory: the circle spans |y| in [0.3743, 0.4743] m, outside the "
            "reach [0.0150, 0.2450] m");
  // A circle around the base axis: joint 1 would have to turn without end.
  EXPECT_EQ(single_error("trajectory:\n  centre_m: [0.01, 0.0]\n  radius_m: 0.1\n"),
            "sim.yaml:2:3: trajectory: the circle (radius 0.1000 m) encloses the base axis "
            "(|centre_m| = 0.0100 m); joint 1 would turn without bound");
  // Reachable but outside the configured workspace.
  EXPECT_TRUE(starts_with(single_error("trajectory:\n  radius_m: 0.092\n"),
                          "sim.yaml:2:3: trajectory: the circle spans |y| in [0.0580, 0.2420] m, "
                          "outside limits.workspace [0.0300, 0.2400] m"));
}

TEST(ConfigErrors, VoltageLimitBeyondTheDac) {
  EXPECT_EQ(single_error("limits:\n  u_max_V: [12, 10]\n"),
            "sim.yaml:2:12: limits.u_max_V: expected 2 voltages in (0, 10] (the D/A range is "
            "+-10 V), got [12, 10]");
  EXPECT_TRUE(parse_config("limits:\n  u_max_V: [10, 2.5]\n", "s").config);
}

TEST(ConfigErrors, YamlSyntaxError) {
  EXPECT_EQ(single_error("loop:\n  period_s: 0.001\n  priority: [80\n"),
            "sim.yaml:4:1: (document): YAML syntax error: end of sequence flow not found");
  EXPECT_EQ(single_error("loop:\n  period_s: 0.001\n priority: 80\n"),
            "sim.yaml:3:2: (document): YAML syntax error: end of map not found");
  EXPECT_TRUE(starts_with(single_error("loop:\n\tperiod_s: 0.001\n"),
                          "sim.yaml:2:10: (document): YAML syntax error:"));
}

TEST(ConfigErrors, EmptyOrNotAMapping) {
  EXPECT_EQ(single_error(""),
            "sim.yaml:1:1: (document): the file is empty; expected a mapping of sections");
  EXPECT_EQ(single_error("- a\n- b\n"), "sim.yaml:1:1: (document): expected a mapping, got [a, b]");
}

TEST(ConfigErrors, MissingFile) {
  const ConfigResult r = load_config("/nonexistent/armctl/sim.yaml");
  EXPECT_FALSE(r.config);
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(r.errors[0],
            "/nonexistent/armctl/sim.yaml: cannot open config file: No such file or directory");
}

TEST(ConfigErrors, AllErrorsOfAFileAreReported) {
  const ConfigResult r = parse_config(
      "loop:\n"                  // 1
      "  priorty: 80\n"          // 2 unknown key
      "plant:\n"                 // 3
      "  substeps: ten\n"        // 4 wrong type
      "controller:\n"            // 5
      "  synthetic_velocity:\n"  // 6
      "    Kp: [-1, 0.8]\n"      // 7 wrong sign
      "    A: [2500, 500]\n"     // 8 unstable filter
      "limits:\n"                // 9
      "  u_max_V: [12, 10]\n",   // 10 beyond the D/A
      "sim.yaml");
  EXPECT_FALSE(r.config);
  ASSERT_EQ(r.errors.size(), 5u) << joined(r.errors);
  EXPECT_TRUE(starts_with(r.errors[0], "sim.yaml:2:3: loop.priorty: unknown key")) << r.errors[0];
  EXPECT_TRUE(starts_with(r.errors[1], "sim.yaml:4:13: plant.substeps: expected an integer"))
      << r.errors[1];
  EXPECT_TRUE(starts_with(r.errors[2], "sim.yaml:7:9: controller.synthetic_velocity.Kp: expected"))
      << r.errors[2];
  EXPECT_TRUE(starts_with(r.errors[3], "sim.yaml:8:8: controller.synthetic_velocity.A: expected"))
      << r.errors[3];
  EXPECT_TRUE(starts_with(r.errors[4], "sim.yaml:10:12: limits.u_max_V: expected")) << r.errors[4];
}

// --- Regressions for loader bugs fixed with these tests ----------------------------------------

TEST(ConfigErrors, DuplicateKeysAreReported) {
  // yaml-cpp keeps the first of two equal keys and drops the second without a word.
  EXPECT_EQ(single_error("loop:\n  period_s: 0.002\nloop:\n  period_s: 0.003\n"),
            "sim.yaml:3:1: loop: duplicate key (only one is allowed)");
  EXPECT_EQ(single_error("plant:\n  substeps: 10\n  substeps: 20\n"),
            "sim.yaml:3:3: plant.substeps: duplicate key (only one is allowed)");
}

TEST(ConfigErrors, IntegersAreDecimal) {
  // "02000" is 2000 (YAML 1.2), not octal 1024; hexadecimal is not a count.
  const ConfigResult r = parse_config("plant:\n  counts_per_rev: 02000\n", "sim.yaml");
  ASSERT_TRUE(r.config) << joined(r.errors);
  EXPECT_EQ(r.config->plant.counts_per_rev, 2000);
  EXPECT_EQ(single_error("plant:\n  counts_per_rev: 0x10\n"),
            "sim.yaml:2:19: plant.counts_per_rev: expected a count 0..16777216 (0: exact "
            "positions), got 0x10");
}

TEST(ConfigErrors, EncoderChannelErrorsKeepTheirPositionAndAreReportedOnce) {
  const ConfigResult r = parse_config(
      "hal:\n"
      "  comedi:\n"
      "    encoders:\n"
      "      - {subdevice: 5, channel: 0, sign: 2, counts_per_rev: 2000}\n"
      "      - {subdevice: 5, chanel: 1}\n",
      "rig.yaml");
  ASSERT_EQ(r.errors.size(), 2u) << joined(r.errors);
  EXPECT_EQ(r.errors[0], "rig.yaml:4:42: hal.comedi.encoders[0].sign: expected 1 or -1, got 2");
  EXPECT_EQ(r.errors[1],
            "rig.yaml:5:24: hal.comedi.encoders[1].chanel: unknown key (known keys: channel, "
            "counts_per_rev, q0_deg, sign, subdevice)");
}

TEST(ConfigErrors, AnOversizeFileIsRefusedUnread) {
  const std::string path = ::testing::TempDir() + "armctl-oversize.yaml";
  {
    // A valid start, then a comment that makes the file one byte too large: refused for its
    // size alone, whatever it holds.
    std::ofstream out(path, std::ios::binary);
    const std::string head = test::file_text(source("config/sim.yaml"));
    out << head << "#" << std::string(kMaxConfigBytes - head.size(), 'x');
  }
  const ConfigResult r = load_config(path);
  std::remove(path.c_str());
  EXPECT_FALSE(r.config);
  ASSERT_EQ(r.errors.size(), 1u) << joined(r.errors);
  EXPECT_EQ(r.errors[0], path + ": config file is " + std::to_string(kMaxConfigBytes + 1) +
                             " bytes, more than the limit of " + std::to_string(kMaxConfigBytes) +
                             " (is this the right file?)");
  // The shipped file itself is far below the limit and loads.
  EXPECT_TRUE(load_config(source("config/sim.yaml")).config);
}

}  // namespace
}  // namespace armctl

namespace armctl {
namespace config_strict_test {

std::string only_error(const std::string& text) {
  const ConfigResult r = parse_config(text, "sim.yaml");
  EXPECT_FALSE(r.config) << "accepted:\n" << text;
  return r.errors.empty() ? std::string() : r.errors.front();
}

// What the adversarial test slipped past the loader, each refused naming the key.
TEST(ConfigStrict, QuotedNumbersAndYaml11BooleansAreRefused) {
  EXPECT_EQ(only_error("loop: {priority: \" 80\"}\n"),
            "sim.yaml:1:18: loop.priority: expected a SCHED_FIFO priority 1..99, got \" 80\" (a "
            "quoted string)");
  EXPECT_EQ(only_error("run: {autostart: \"true\"}\n"),
            "sim.yaml:1:18: run.autostart: expected true or false, got \"true\" (a quoted string)");
  EXPECT_EQ(only_error("run: {autostart: yes}\n"),
            "sim.yaml:1:18: run.autostart: expected true or false, got yes");
  EXPECT_EQ(only_error("loop: {period_s: '0.001'}\n"),
            "sim.yaml:1:18: loop.period_s: expected a period in [1e-5, 0.1] s, got \"0.001\" (a "
            "quoted string)");
  EXPECT_TRUE(parse_config("run: {autostart: true}\nloop: {priority: 80}\n", "sim.yaml").config);
}

TEST(ConfigStrict, ASecondDocumentIsRefused) {
  EXPECT_EQ(only_error("loop: {priority: 80}\n---\nloop: {priority: 9}\n"),
            "sim.yaml:2:1: (document): a second YAML document (after ---); a config file holds "
            "exactly one");
}

TEST(ConfigStrict, ASocketPathWithANulIsRefused) {
  EXPECT_EQ(only_error("socket: {path: \"/tmp/a\\0b.sock\"}\n"),
            "sim.yaml:1:9: socket.path: expected a socket path of 1..107 characters without NUL "
            "bytes");
}

TEST(ConfigStrict, AnInfeasibleSpeedIsRefusedNamingTimeJointValueAndLimit) {
  const std::string base = test::source_path("config/sim.yaml");
  std::ifstream in(base);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string key = "  speed_mps: 0.30";
  ASSERT_NE(text.find(key), std::string::npos);
  const std::string fast =
      std::string(text).replace(text.find(key), key.size(), "  speed_mps: 1e6");
  const std::string err = only_error(fast);
  EXPECT_NE(err.find("trajectory: at t = 0.000 s joint 1 speed"), std::string::npos) << err;
  EXPECT_NE(err.find("exceeds limits.max_joint_speed_rad_s = 30 rad/s"), std::string::npos) << err;
  const std::string quick = std::string(text).replace(text.find(key), key.size(), "  speed_mps: 3");
  const std::string err2 = only_error(quick);
  EXPECT_NE(err2.find("V by the model's inverse dynamics, over 90 % of limits.u_max_V = 10 V"),
            std::string::npos)
      << err2;
  EXPECT_TRUE(parse_config(text, "sim.yaml").config) << "the paper's 0.3 m/s is feasible";
}

TEST(ConfigStrict, AnUnknownSocketGroupFailsTheHostCheck) {
  auto cfg = test::shipped_sim_config();
  Config c = *cfg;
  c.socket.group = "armctl-no-such-group";
  const std::vector<std::string> e = check_on_this_host(c);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NE(e[0].find("socket.group: no such group on this host: armctl-no-such-group"),
            std::string::npos)
      << e[0];
  c.socket.group = "root";
  EXPECT_TRUE(check_on_this_host(c).empty());
}

}  // namespace config_strict_test
}  // namespace armctl
