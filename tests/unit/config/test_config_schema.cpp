// The configuration schema (config/schema.h) is the one list of keys: the reader reads every
// key it names, the reload classification follows its classes, and the README's table is
// generated from it.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "config/config.h"
#include "config/schema.h"
#include "support/test_support.h"
#include "tuning/gain_space.h"

namespace armctl {
namespace {

using test::joined;

std::string whole_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The keys of the reference table, in its order, with the row's cells.
std::map<std::string, std::vector<std::string>> reference_rows(std::vector<std::string>* order) {
  std::map<std::string, std::vector<std::string>> rows;
  std::istringstream in(config_reference_markdown());
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::string cell;
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '|' && line[i - 1] != '\\') {
        cells.push_back(cell);
        cell.clear();
      } else {
        cell += line[i];
      }
    }
    const std::string key = cells.at(0).substr(2, cells.at(0).size() - 4);  // " `key` "
    if (order) order->push_back(key);
    rows[key] = cells;
  }
  return rows;
}

// "a.b.c: v" as nested YAML: "a:\n  b:\n    c: v\n".
std::string nested_yaml(const std::string& key, const std::string& value) {
  std::string yaml;
  std::string indent;
  std::size_t start = 0;
  for (std::size_t dot = key.find('.'); dot != std::string::npos; dot = key.find('.', start)) {
    yaml += indent + key.substr(start, dot - start) + ":\n";
    indent += "  ";
    start = dot + 1;
  }
  return yaml + indent + key.substr(start) + ": " + value + "\n";
}

TEST(ConfigSchema, TheReadmeTableIsTheGeneratedOne) {
  const std::string readme = whole_file(std::string(ARMCTL_SOURCE_DIR) + "/README.md");
  const std::string begin_mark = "<!-- config-reference:";
  const std::string end_mark = "<!-- end of config-reference -->";
  const std::size_t begin = readme.find(begin_mark);
  ASSERT_NE(begin, std::string::npos) << "README.md has no configuration table marker";
  const std::size_t table = readme.find('\n', begin) + 1;
  const std::size_t end = readme.find(end_mark, table);
  ASSERT_NE(end, std::string::npos);
  EXPECT_EQ(readme.substr(table, end - table), config_reference_markdown())
      << "the README's configuration table is stale: run scripts/update-config-reference";
}

TEST(ConfigSchema, EveryRowSaysWhatItAcceptsItsDefaultAndItsReloadClass) {
  std::vector<std::string> order;
  const auto rows = reference_rows(&order);
  ASSERT_GE(rows.size(), 50u);
  for (const auto& [key, cells] : rows) {
    ASSERT_EQ(cells.size(), 5u) << key;
    EXPECT_GT(cells[1].size(), 3u) << key << ": no 'accepts'";
    EXPECT_GT(cells[3].size(), 2u) << key << ": no default";
    const std::string reload = cells[4];
    EXPECT_TRUE(reload.find("live") != std::string::npos ||
                reload.find("Ready") != std::string::npos ||
                reload.find("restart") != std::string::npos)
        << key << ": " << reload;
  }
}

// Each key of the schema is read: a mapping where its value belongs is an error that names
// exactly that key, or for hal.comedi (a mapping itself) the unknown key inside it. A schema key
// the reader skipped would be accepted.
TEST(ConfigSchema, TheReaderReadsEveryKeyOfTheSchema) {
  std::vector<std::string> order;
  reference_rows(&order);
  for (const std::string& key : order) {
    const ConfigResult r = parse_config(nested_yaml(key, "{x: 1}"), "s.yaml");
    EXPECT_FALSE(r.config) << key << " accepted a mapping";
    ASSERT_FALSE(r.errors.empty()) << key;
    const std::string& e = r.errors.front();
    EXPECT_TRUE(e.find(": " + key + ": expected ") != std::string::npos ||
                e.find(": " + key + ".x: unknown key") != std::string::npos)
        << key << ": " << joined(r.errors);
  }
}

TEST(ConfigSchema, AnUnknownKeyListsTheSchemasKeys) {
  const ConfigResult r = parse_config("run: {autostrat: true}\n", "s.yaml");
  ASSERT_EQ(r.errors.size(), 1u) << joined(r.errors);
  EXPECT_NE(r.errors[0].find("known keys: approach, autostart, hold_settle_s, hold_window_counts, "
                             "max_start_offset_m, reload_on_change, stop_ramp_s, stop_time_s"),
            std::string::npos)
      << r.errors[0];
}

const Config& default_config() {
  static const Config c;
  return c;
}

TEST(ConfigSchema, ChangesAreFoundAndClassifiedKeyByKey) {
  EXPECT_TRUE(config_changes(default_config(), default_config()).empty());
  Config b = default_config();
  b.loop.period_s = 2e-3;
  b.controller.synthetic_velocity.kp(1) = 1.0;
  b.model.theta[3] *= 1.1;
  b.plant.faults.push_back(InjectedFault{});
  b.hal.comedi.heartbeat.channel = 3;
  b.run.autostart = true;
  const std::vector<FieldChange> c = config_changes(default_config(), b);
  std::vector<std::string> got;
  got.reserve(c.size());
  for (const auto& f : c) got.push_back(f.key + "=" + to_string(f.reload));
  EXPECT_EQ(got, (std::vector<std::string>{"loop.period_s=restart", "run.autostart=live",
                                           "hal.comedi=restart", "model.theta=Ready",
                                           "plant.faults=restart",
                                           "controller.synthetic_velocity.Kp=live"}));
}

TEST(ConfigSchema, AReloadIsRefusedByTheChangedKeysClass) {
  Config gains = default_config();
  gains.controller.inverse_dynamics.kv(0) = 30.0;
  gains.limits.u_max_V(1) = 5.0;
  EXPECT_EQ(reload_refusal(default_config(), gains, ArmMotion::kMoving), std::nullopt)
      << "gains and limits are live";

  Config traj = default_config();
  traj.trajectory.radius_m = 0.04;
  EXPECT_EQ(reload_refusal(default_config(), traj, ArmMotion::kStill), std::nullopt)
      << "a trajectory changes in Ready";
  EXPECT_EQ(reload_refusal(default_config(), traj, ArmMotion::kHeld), std::nullopt)
      << "and in Holding (approached from the hold point at the next start)";
  EXPECT_EQ(reload_refusal(default_config(), traj, ArmMotion::kMoving),
            "trajectory.radius_m cannot change while the arm moves; stop first (nothing was "
            "applied)");
  Config model = default_config();
  model.model.l1_m = 0.16;
  EXPECT_EQ(reload_refusal(default_config(), model, ArmMotion::kStill), std::nullopt);
  EXPECT_EQ(reload_refusal(default_config(), model, ArmMotion::kHeld),
            "model.l1_m cannot change while Holding; release first (nothing was applied)");

  Config both = traj;
  both.socket.mode = 0600;
  EXPECT_EQ(reload_refusal(default_config(), both, ArmMotion::kStill),
            "socket.mode differs and needs a restart; nothing was applied")
      << "a restart-only key is named first, in any state";
  Config plant = default_config();
  plant.plant.noise_seed = 7;
  EXPECT_EQ(reload_refusal(default_config(), plant, ArmMotion::kStill),
            "plant.noise_seed differs and needs a restart; nothing was applied");
  // On the rig's backend the simulated arm is read by nothing: its keys reload in any state.
  Config rig = default_config();
  rig.hal.backend = HalBackend::kComedi;
  Config rig_plant = rig;
  rig_plant.plant.noise_seed = 7;
  rig_plant.plant.theta[0] *= 1.1;
  rig_plant.plant.faults.push_back(InjectedFault{});
  EXPECT_EQ(reload_refusal(rig, rig_plant, ArmMotion::kMoving), std::nullopt);
  Config back_to_sim = rig_plant;
  back_to_sim.hal.backend = HalBackend::kSim;
  EXPECT_EQ(reload_refusal(rig, back_to_sim, ArmMotion::kStill),
            "hal.backend differs and needs a restart; nothing was applied");
}

TEST(ConfigSchema, TheTunersGainNamesAreTheSchemas) {
  EXPECT_EQ(gain_keys(ControllerKind::kSyntheticVelocity),
            (std::vector<std::string>{"Kp", "Ki", "A", "Ko"}));
  EXPECT_EQ(gain_keys(ControllerKind::kInverseDynamics), (std::vector<std::string>{"Kp", "Kv"}));
  ControllerConfig c;
  Vec2* a = gain_ref(c, "synthetic_velocity", "A");
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a, &c.synthetic_velocity.a);
  EXPECT_EQ(gain_ref(c, "inverse_dynamics", "Kv"), &c.inverse_dynamics.kv);
  EXPECT_EQ(gain_ref(c, "inverse_dynamics", "Ko"), nullptr);
  EXPECT_EQ(gain_ref(c, "nonsense", "Kp"), nullptr);
}

}  // namespace
}  // namespace armctl
