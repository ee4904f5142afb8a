// The validation of plant.faults (sim backend only), loop.stall_limit_ms and
// limits.encoder_frozen_*.
#include <gtest/gtest.h>

#include <string>

#include "config/config.h"
#include "hal/sim/sim_config.h"
#include "hal/sim/sim_plant.h"
#include "support/test_support.h"

namespace armctl {
namespace {

using test::joined;

std::string fi_single_error(const std::string& text) {
  const ConfigResult r = parse_config(text, "f.yaml");
  EXPECT_FALSE(r.config) << "accepted:\n" << text;
  EXPECT_EQ(r.errors.size(), 1u) << joined(r.errors);
  return r.errors.empty() ? std::string() : r.errors.front();
}

TEST(FaultInjectionConfig, EntriesAreReadWithTheirDefaults) {
  const ConfigResult r = parse_config(
      "plant:\n"
      "  faults:\n"
      "    - {kind: encoder_glitch, at_s: 2.0, joint: 2, counts: -500}\n"
      "    - {kind: encoder_freeze, at_s: 1, joint: 1}\n"
      "    - {kind: dac_write_fail, at_s: 0}\n"
      "    - {kind: corrupt_parameter, at_s: 3.5}\n",
      "f.yaml");
  ASSERT_TRUE(r.config) << joined(r.errors);
  const auto& f = r.config->plant.faults;
  ASSERT_EQ(f.size(), 4u);
  EXPECT_EQ(f[0].kind, InjectedFaultKind::kEncoderGlitch);
  EXPECT_EQ(f[0].joint, 1);
  EXPECT_EQ(f[0].counts, -500);
  EXPECT_DOUBLE_EQ(f[0].at_s, 2.0);
  EXPECT_EQ(f[1].kind, InjectedFaultKind::kEncoderFreeze);
  EXPECT_EQ(f[1].joint, 0);
  EXPECT_EQ(f[2].kind, InjectedFaultKind::kDacWriteFail);
  EXPECT_EQ(f[3].kind, InjectedFaultKind::kCorruptParameter);
  EXPECT_EQ(f[3].joint, 0) << "corrupt_parameter's joint defaults to 1";
  // The defaults of the new limits.
  const ConfigResult d = parse_config("{}\n", "f.yaml");
  ASSERT_TRUE(d.config);
  EXPECT_TRUE(d.config->plant.faults.empty());
  EXPECT_DOUBLE_EQ(d.config->loop.stall_limit_ms, 20.0);
  EXPECT_GT(d.config->limits.encoder_frozen_s, 0.0);
  // The SimHal takes every kind, corrupt_parameter too (the core applies it to the controllers
  // when the sim backend's FaultInjector says so); at_s becomes whole periods.
  SimPlantParams p;
  add_sim_faults(r.config->plant, r.config->loop.period_s, p);
  ASSERT_EQ(p.fault_count, 4u);
  EXPECT_EQ(p.faults[0].at_periods, 2000u);
  EXPECT_EQ(p.faults[0].joint, 1);
  EXPECT_EQ(p.faults[2].kind, SimFaultKind::kDacWriteFail);
  EXPECT_EQ(p.faults[3].kind, SimFaultKind::kCorruptGain);
  EXPECT_EQ(p.faults[3].at_periods, 3500u);
}

TEST(FaultInjectionConfig, BadEntriesNameTheirPosition) {
  EXPECT_EQ(fi_single_error("plant:\n  faults:\n    - {kind: meteor, at_s: 1}\n"),
            "f.yaml:3:14: plant.faults[0].kind: expected one of encoder_glitch | encoder_freeze | "
            "dac_write_fail | corrupt_parameter | external_torque | payload | amplifier_loss, got "
            "meteor");
  EXPECT_EQ(fi_single_error("plant:\n  faults:\n    - {kind: encoder_freeze, joint: 1}\n"),
            "f.yaml:3:7: plant.faults[0].at_s: missing (required for encoder_freeze)");
  EXPECT_EQ(fi_single_error("plant:\n  faults:\n    - {kind: encoder_freeze, at_s: 1, joint: 3}\n"),
            "f.yaml:3:46: plant.faults[0].joint: expected a joint, 1 or 2, got 3");
  EXPECT_EQ(fi_single_error("plant:\n  faults:\n    - {kind: encoder_glitch, at_s: 1, joint: 1, "
                            "counts: 0}\n"),
            "f.yaml:3:57: plant.faults[0].counts: expected a non-zero jump in counts, "
            "|counts| <= 16777216, got 0");
  EXPECT_EQ(fi_single_error(
                "plant:\n  faults:\n    - {kind: encoder_freeze, at_s: 1, joint: 1, counts: 5}\n"),
            "f.yaml:3:49: plant.faults[0].counts: unknown key (known keys: at_s, joint, kind)");
  EXPECT_EQ(fi_single_error("plant:\n  faults:\n    - {kind: dac_write_fail, at_s: -1}\n"),
            "f.yaml:3:36: plant.faults[0].at_s: expected a time in [0, 1e6] s after entering "
            "Running, got -1");
  EXPECT_EQ(fi_single_error("plant:\n  faults: {kind: dac_write_fail}\n"),
            "f.yaml:2:11: plant.faults: expected a list of faults like {kind: encoder_glitch, "
            "at_s: 2.0, ...}, got {kind: dac_write_fail}");
  EXPECT_EQ(fi_single_error("plant:\n  faults:\n    - dac_write_fail\n"),
            "f.yaml:3:7: plant.faults[0]: expected a mapping {kind: ..., at_s: ...}, got "
            "dac_write_fail");
  EXPECT_EQ(fi_single_error("plant:\n  counts_per_rev: 0\n  faults:\n"
                            "    - {kind: encoder_glitch, at_s: 1, joint: 1, counts: 9}\n"),
            "f.yaml:4:57: plant.faults[0].counts: an encoder glitch needs a quantised encoder, but "
            "plant.counts_per_rev is 0");
  std::string nine = "plant:\n  faults:\n";
  for (int i = 0; i < 9; ++i) nine += "    - {kind: dac_write_fail, at_s: 1}\n";
  EXPECT_EQ(fi_single_error(nine), "f.yaml:3:5: plant.faults: expected at most 8 faults, got 9");
}

TEST(FaultInjectionConfig, LoadsOnTheArmAreReadWithTheirDefaults) {
  const ConfigResult r = parse_config(
      "plant:\n"
      "  faults:\n"
      "    - {kind: external_torque, at_s: 2.0, joint: 2, torque_V: -12.5, duration_s: 0.05}\n"
      "    - {kind: payload, at_s: 1.5, theta: [0.06, 0.005, 0.004, 0.02, 0.03, 0.02, 0.007, "
      "0.0071, 0.0571, 0.0067, 0.0554, 0.0105]}\n"
      "    - {kind: payload, at_s: 1.5, joint: 2, theta: [0.06, 0.005, 0.004, 0.02, 0.03, 0.02, "
      "0.007, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]}\n"
      "    - {kind: amplifier_loss, at_s: 3, joint: 1, gain: 0}\n",
      "f.yaml");
  ASSERT_TRUE(r.config) << joined(r.errors);
  const auto& f = r.config->plant.faults;
  ASSERT_EQ(f.size(), 4u);
  EXPECT_EQ(f[0].kind, InjectedFaultKind::kExternalTorque);
  EXPECT_EQ(f[0].joint, 1);
  EXPECT_DOUBLE_EQ(f[0].torque_V, -12.5);
  EXPECT_DOUBLE_EQ(f[0].duration_s, 0.05);
  EXPECT_EQ(f[1].kind, InjectedFaultKind::kPayload);
  EXPECT_DOUBLE_EQ(f[1].theta[0], 0.06);
  EXPECT_DOUBLE_EQ(f[1].theta[11], 0.0105);
  EXPECT_EQ(f[1].joint, 0) << "a payload's joint is optional";
  EXPECT_EQ(f[2].joint, 1);
  EXPECT_EQ(f[2].theta, f[1].theta);
  EXPECT_EQ(f[3].kind, InjectedFaultKind::kAmplifierLoss);
  EXPECT_DOUBLE_EQ(f[3].gain, 0.0);
  EXPECT_STREQ(to_string(f[0].kind), "external_torque");
  SimPlantParams p;
  add_sim_faults(r.config->plant, r.config->loop.period_s, p);
  ASSERT_EQ(p.fault_count, 4u);
  EXPECT_EQ(p.faults[0].kind, SimFaultKind::kExternalTorque);
  EXPECT_EQ(p.faults[0].at_periods, 2000u);
  EXPECT_EQ(p.faults[0].duration_periods, 50u);
  EXPECT_DOUBLE_EQ(p.faults[0].torque_V, -12.5);
  EXPECT_EQ(p.faults[1].kind, SimFaultKind::kPayload);
  EXPECT_EQ(p.faults[1].theta, f[1].theta);
  EXPECT_EQ(p.faults[3].kind, SimFaultKind::kAmplifierLoss);
  EXPECT_EQ(p.faults[3].joint, 0);
  EXPECT_DOUBLE_EQ(p.faults[3].gain, 0.0);
}

TEST(FaultInjectionConfig, BadLoadsNameTheirPosition) {
  const std::string head = "plant:\n  faults:\n    - ";
  EXPECT_EQ(fi_single_error(head + "{kind: external_torque, at_s: 1, joint: 1, duration_s: 1}\n"),
            "f.yaml:3:7: plant.faults[0].torque_V: missing (required for external_torque)");
  EXPECT_EQ(fi_single_error(head + "{kind: external_torque, at_s: 1, joint: 1, torque_V: 5, "
                                   "duration_s: -0.1}\n"),
            "f.yaml:3:75: plant.faults[0].duration_s: expected a duration in (0, 1e6] s, got -0.1");
  EXPECT_EQ(fi_single_error(head + "{kind: external_torque, at_s: 1, joint: 1, torque_V: 25, "
                                   "duration_s: 1}\n"),
            "f.yaml:3:60: plant.faults[0].torque_V: expected a non-zero torque in [-20, 20] V (the "
            "model's volt units, added after the D/A), got 25");
  EXPECT_EQ(fi_single_error(head + "{kind: amplifier_loss, at_s: 1, joint: 2, gain: 1.5}\n"),
            "f.yaml:3:55: plant.faults[0].gain: expected a fraction of the command in [0, 1] (0: "
            "the phase is lost), got 1.5");
  EXPECT_EQ(fi_single_error(head + "{kind: amplifier_loss, at_s: 1, gain: 0.5}\n"),
            "f.yaml:3:7: plant.faults[0].joint: missing (required for amplifier_loss)");
  EXPECT_EQ(
      fi_single_error(head + "{kind: amplifier_loss, at_s: 1, joint: 1, gain: 0, torque_V: 3}\n"),
      "f.yaml:3:58: plant.faults[0].torque_V: unknown key (known keys: at_s, gain, joint, "
      "kind)");
  EXPECT_EQ(fi_single_error(head + "{kind: payload, at_s: 1, gain: 1, theta: [0.048, 0.0037, "
                                   "0.0033, 0.0161, 0.022, 0.0162, 0.007, 0.0071, 0.0571, 0.0067, "
                                   "0.0554, 0.0105]}\n"),
            "f.yaml:3:32: plant.faults[0].gain: unknown key (known keys: at_s, joint, kind, "
            "theta)");
  EXPECT_EQ(fi_single_error(head + "{kind: payload, at_s: 1}\n"),
            "f.yaml:3:7: plant.faults[0].theta: missing (required for payload)");
  EXPECT_EQ(fi_single_error(head + "{kind: payload, at_s: 1, theta: [1, 1, 1, 1, 1, 1, 1, 1, "
                                   "1, 1, 1]}\n"),
            "f.yaml:3:39: plant.faults[0].theta: expected 12 numbers (Table 1's theta_1..12 with "
            "the mass on), got [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1]");
  // theta_1 theta_6 < theta_3 theta_4: M-bar is not positive definite at any q2.
  const std::string bad = fi_single_error(
      head +
      "{kind: payload, at_s: 1, theta: [0.01, 0.001, 0.05, 0.05, 0.001, 0.01, 0.007, "
      "0.0071, 0.0571, 0.0067, 0.0554, 0.0105]}\n");
  EXPECT_EQ(bad.rfind("f.yaml:3:39: plant.faults[0].theta: ", 0), 0u) << bad;
  EXPECT_NE(bad.find("positive definite"), std::string::npos) << bad;
  const std::string negative = fi_single_error(
      head +
      "{kind: payload, at_s: 1, theta: [0.048, 0.0037, 0.0033, 0.0161, 0.022, 0.0162, "
      "-0.007, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]}\n");
  EXPECT_EQ(negative.rfind("f.yaml:3:39: plant.faults[0].theta: ", 0), 0u) << negative;
}

TEST(FaultInjectionConfig, NeverOnTheRig) {
  std::string rig = test::file_text(test::source_path("config/rig.yaml"));
  const auto at = rig.find("  noise_seed: 1\n");
  ASSERT_NE(at, std::string::npos);
  rig.insert(at + 16, "  faults: [{kind: dac_write_fail, at_s: 1}]\n");
  const ConfigResult r = parse_config(rig, "rig.yaml");
  ASSERT_FALSE(r.config);
  ASSERT_EQ(r.errors.size(), 1u) << joined(r.errors);
  EXPECT_NE(r.errors[0].find("plant.faults: fault injection is for the sim backend only, but "
                             "hal.backend is comedi"),
            std::string::npos)
      << r.errors[0];
  EXPECT_EQ(r.errors[0].rfind("rig.yaml:", 0), 0u) << r.errors[0];
}

TEST(FaultInjectionConfig, NewLimitsAreRangeChecked) {
  EXPECT_EQ(fi_single_error("loop:\n  stall_limit_ms: 0.5\n"),
            "f.yaml:2:19: loop.stall_limit_ms: expected a duration in [1, 10000] ms, got 0.5");
  EXPECT_EQ(fi_single_error("limits:\n  encoder_frozen_s: 0\n"),
            "f.yaml:2:21: limits.encoder_frozen_s: expected a duration in (0, 60] s, got 0");
  EXPECT_EQ(fi_single_error("limits:\n  encoder_frozen_u_V: 11\n"),
            "f.yaml:2:23: limits.encoder_frozen_u_V: expected a voltage in (0, 10] V, got 11");
  const ConfigResult ok =
      parse_config("loop:\n  stall_limit_ms: 1000\nlimits:\n  encoder_frozen_s: 0.5\n", "f.yaml");
  ASSERT_TRUE(ok.config) << joined(ok.errors);
  EXPECT_DOUBLE_EQ(ok.config->loop.stall_limit_ms, 1000.0);
  EXPECT_DOUBLE_EQ(ok.config->limits.encoder_frozen_s, 0.5);
}

}  // namespace
}  // namespace armctl
