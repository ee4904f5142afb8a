// The keys hal.comedi gained with the Comedi backend: encoders[i].q0_deg (the joint angle at
// the preload count, default plant.q0_deg) and dacs[i].limit_V, and the shipped configurations.
#include <gtest/gtest.h>

#include <string>

#include "config/config.h"
#include "support/test_support.h"

namespace armctl {
namespace {

using test::joined;

TEST(ComediConfig, EncoderStartAngleDefaultsToThePlantStartPosture) {
  const ConfigResult r = parse_config(
      "plant:\n"
      "  q0_deg: [40, 100]\n"
      "hal:\n"
      "  comedi:\n"
      "    encoders:\n"
      "      - {subdevice: 5, channel: 0}\n"
      "      - {subdevice: 5, channel: 1, q0_deg: 95.5}\n",
      "rig.yaml");
  ASSERT_TRUE(r.config) << joined(r.errors);
  EXPECT_EQ(r.config->hal.comedi.encoder_q0_deg[0], 40.0);
  EXPECT_EQ(r.config->hal.comedi.encoder_q0_deg[1], 95.5);
}

TEST(ComediConfig, DacLimitDefaultsToTheRangeAndIsChecked) {
  const ConfigResult ok = parse_config(
      "hal:\n"
      "  comedi:\n"
      "    dacs:\n"
      "      - {subdevice: 1, channel: 0, range: 0, sign: 1, limit_V: 6.5}\n"
      "      - {subdevice: 1, channel: 1}\n",
      "rig.yaml");
  ASSERT_TRUE(ok.config) << joined(ok.errors);
  EXPECT_EQ(ok.config->hal.comedi.dac_limit_V[0], 6.5);
  EXPECT_EQ(ok.config->hal.comedi.dac_limit_V[1], 0.0);  // 0: the range's full scale
  const ConfigResult bad = parse_config(
      "hal:\n"
      "  comedi:\n"
      "    dacs:\n"
      "      - {subdevice: 1, channel: 0, limit_V: -3}\n"
      "      - {subdevice: 1, channel: 1, limit_v: 3}\n",
      "rig.yaml");
  ASSERT_EQ(bad.errors.size(), 2u) << joined(bad.errors);
  EXPECT_EQ(bad.errors[0],
            "rig.yaml:4:45: hal.comedi.dacs[0].limit_V: expected a voltage in (0, 100] [V] (the "
            "output's |u| clamp), got -3");
  EXPECT_EQ(bad.errors[1],
            "rig.yaml:5:36: hal.comedi.dacs[1].limit_v: unknown key (known keys: channel, "
            "limit_V, range, sign, subdevice)");
}

TEST(ComediConfig, StartPostureOfTheRigIsCheckedAgainstTheLimits) {
  const ConfigResult r = parse_config(
      "hal:\n"
      "  backend: comedi\n"
      "  comedi:\n"
      "    encoders:\n"
      "      - {subdevice: 5, channel: 0, q0_deg: 45}\n"
      "      - {subdevice: 5, channel: 1, q0_deg: 0}\n",
      "rig.yaml");
  ASSERT_EQ(r.errors.size(), 1u) << joined(r.errors);
  EXPECT_EQ(r.errors[0],
            "rig.yaml:2:3: hal.comedi.encoders.q0_deg: the start posture lies outside "
            "limits.workspace or near a singular posture");
}

TEST(ComediConfig, ShippedConfigurationsLoad) {
  for (const char* name : {"rig.yaml", "comedi-test.yaml"}) {
    const ConfigResult r = load_config(std::string(ARMCTL_SOURCE_DIR) + "/config/" + name);
    ASSERT_TRUE(r.config) << name << ": " << joined(r.errors);
    EXPECT_EQ(r.config->hal.backend, HalBackend::kComedi) << name;
  }
  const ConfigResult t = load_config(std::string(ARMCTL_SOURCE_DIR) + "/config/comedi-test.yaml");
  ASSERT_TRUE(t.config);
  const ComediConfig& c = t.config->hal.comedi;
  EXPECT_EQ(c.board, ComediBoard::kGeneric);
  EXPECT_EQ(c.encoders[0].subdevice, 0);
  EXPECT_EQ(c.encoders[0].channel, 2);
  EXPECT_EQ(c.encoders[1].channel, 3);
  EXPECT_EQ(c.encoders[1].sign, -1.0);
  EXPECT_EQ(c.dacs[1].sign, -1.0);
  EXPECT_EQ(c.encoder_q0_deg[1], 90.0);
}

}  // namespace
}  // namespace armctl
