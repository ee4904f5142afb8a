#include "config/config_custom.h"

#include <cmath>
#include <set>
#include <utility>

#include "config/schema.h"
#include "model/physical_theta.h"

namespace armctl::config_yaml {

void read_loop_cpu(Reader& r, const YAML::Node& n, const std::string& path, int& cpu) {
  if (const YAML::Node c = n["cpu"]; c.IsDefined() && c.IsScalar() && c.Scalar() == "auto") {
    cpu = LoopConfig::kCpuAuto;
    return;
  }
  r.integer(
      n, path, "cpu", cpu, [](long long v) { return v >= -1 && v < 1024; },
      "auto, a CPU index, or -1 for no pinning");
}

void read_socket_mode(Reader& r, const YAML::Node& n, const std::string& path, unsigned& mode) {
  const YAML::Node m = n["mode"];
  if (!m.IsDefined()) return;
  unsigned long v = 0;
  bool good = m.IsScalar() && !m.Scalar().empty();
  try {
    std::size_t used = 0;
    if (good) v = std::stoul(m.Scalar(), &used, 8);
    good = good && used == m.Scalar().size() && v <= 0777;
  } catch (const std::exception&) {
    good = false;
  }
  if (good)
    mode = static_cast<unsigned>(v);
  else
    r.error(m.Mark(), Reader::join(path, "mode"),
            "expected an octal file mode like \"0660\", got " + render(m));
}

void read_filter_pole(Reader& r, const YAML::Node& parent, const std::string& path, Vec2& a,
                      double period_s) {
  // The forward-Euler filter x[k+1] = (1 - aT) x[k] + ... is stable only for 0 < aT < 2.
  const double a_max = 2.0 / period_s;
  char what[96];
  std::snprintf(what, sizeof what, "numbers a with 0 < a T < 2, i.e. 0 < a < %g [1/s]", a_max);
  r.vec2(
      parent, path, "A", a, [a_max](double v) { return v > 0.0 && v < a_max; }, what);
}

// Returns false if n is not a mapping. `extra` admits the keys the caller reads itself (the
// encoders' counts_per_rev and q0_deg, the D/As' limit_V), so that the channel is checked in
// place and its errors keep their positions.
namespace {

bool read_comedi_channel(Reader& r, const YAML::Node& n, const std::string& p, ComediChannel& ch,
                         bool has_range, bool has_sign, const std::set<std::string>& extra = {}) {
  std::set<std::string> keys{"subdevice", "channel"};
  if (has_range) keys.insert("range");
  if (has_sign) keys.insert("sign");
  keys.insert(extra.begin(), extra.end());
  if (!r.section(n, p, keys)) return false;
  const auto nonneg = [](long long v) { return v >= 0 && v < 256; };
  r.integer(n, p, "subdevice", ch.subdevice, nonneg, "a subdevice index 0..255");
  r.integer(n, p, "channel", ch.channel, nonneg, "a channel index 0..255");
  if (has_range) r.integer(n, p, "range", ch.range, nonneg, "a range index 0..255");
  if (has_sign)
    r.number(
        n, p, "sign", ch.sign, [](double v) { return v == 1.0 || v == -1.0; }, "1 or -1");
  return true;
}

}  // namespace

// hal.comedi. q0_given[i]: encoders[i].q0_deg was in the file (else parse_config fills in
// plant.q0_deg once the plant section is read).
void read_comedi(Reader& r, const YAML::Node& c, const std::string& p, ComediConfig& comedi,
                 std::array<bool, 2>& q0_given) {
  if (!r.section(c, p, {"device", "board", "encoders", "dacs", "enable", "heartbeat"})) return;
  r.string(c, p, "device", comedi.device);
  r.choice<ComediBoard>(c, p, "board", kComediBoardWords, comedi.board);
  for (const char* list : {"encoders", "dacs"}) {
    const YAML::Node l = c[list];
    if (!l.IsDefined()) continue;
    const std::string lp = p + "." + list;
    if (!l.IsSequence() || l.size() != 2) {
      r.error(l.Mark(), lp, "expected a list of 2 channels, got " + render(l));
      continue;
    }
    for (std::size_t i = 0; i < 2; ++i) {
      const std::string ip = lp + "[" + std::to_string(i) + "]";
      const bool enc = std::string(list) == "encoders";
      if (enc) {
        if (!read_comedi_channel(r, l[i], ip, comedi.encoders[i], false, true,
                                 {"counts_per_rev", "q0_deg"}))
          continue;
        r.integer(
            l[i], ip, "counts_per_rev", comedi.encoder_counts_per_rev[i],
            [](long long v) { return v > 0 && v <= 1 << 24; }, "a positive count");
        q0_given[i] = l[i]["q0_deg"].IsDefined();
        r.number(l[i], ip, "q0_deg", comedi.encoder_q0_deg[i], schema_rules::any,
                 "a joint angle [deg] (the angle at the preload count)");
      } else {
        if (!read_comedi_channel(r, l[i], ip, comedi.dacs[i], true, true, {"limit_V"})) continue;
        r.number(
            l[i], ip, "limit_V", comedi.dac_limit_V[i],
            [](double v) { return v > 0.0 && v <= 100.0; },
            "a voltage in (0, 100] [V] (the output's |u| clamp)");
      }
    }
  }
  const YAML::Node e = c["enable"];
  if (e.IsDefined()) {
    comedi.has_enable = true;
    read_comedi_channel(r, e, p + ".enable", comedi.enable, false, false);
  }
  const YAML::Node hb = c["heartbeat"];
  if (hb.IsDefined()) {
    comedi.has_heartbeat = true;
    read_comedi_channel(r, hb, p + ".heartbeat", comedi.heartbeat, false, false);
  }
}

namespace {

// An external torque's bound [V]: twice the D/A range, a firm push or a collision.
constexpr double kMaxExternalTorqueV = 20.0;

// The list as a whole: a sequence, on the sim backend, not too long. false: refused.
bool check_fault_list(Reader& r, const YAML::Node& n, const std::string& p, const HalConfig& hal) {
  if (!n.IsSequence()) {
    r.error(
        n.Mark(), p,
        "expected a list of faults like {kind: encoder_glitch, at_s: 2.0, ...}, got " + render(n));
    return false;
  }
  if (hal.backend != HalBackend::kSim) {
    // Injected faults belong to the simulated plant; on the rig they must never be active.
    r.error(n.Mark(), p,
            "fault injection is for the sim backend only, but hal.backend is " +
                std::string(to_string(hal.backend)));
    return false;
  }
  if (n.size() > kMaxInjectedFaults) {
    r.error(n.Mark(), p,
            "expected at most " + std::to_string(kMaxInjectedFaults) + " faults, got " +
                std::to_string(n.size()));
    return false;
  }
  return true;
}

// The fault's kind (set in fault) and the keys it admits besides kind and at_s.
void kind_and_keys(const std::string& kind, InjectedFault& fault, std::set<std::string>& keys) {
  if (kind == "encoder_glitch") {
    fault.kind = InjectedFaultKind::kEncoderGlitch;
    keys.insert({"joint", "counts"});
  } else if (kind == "encoder_freeze") {
    fault.kind = InjectedFaultKind::kEncoderFreeze;
    keys.insert("joint");
  } else if (kind == "dac_write_fail") {
    fault.kind = InjectedFaultKind::kDacWriteFail;
  } else if (kind == "external_torque") {
    fault.kind = InjectedFaultKind::kExternalTorque;
    keys.insert({"joint", "torque_V", "duration_s"});
  } else if (kind == "payload") {
    fault.kind = InjectedFaultKind::kPayload;
    keys.insert({"joint", "theta"});
  } else if (kind == "amplifier_loss") {
    fault.kind = InjectedFaultKind::kAmplifierLoss;
    keys.insert({"joint", "gain"});
  } else {
    fault.kind = InjectedFaultKind::kCorruptParameter;
    keys.insert("joint");
  }
}

// Each kind's required keys: corrupt_parameter's joint defaults to 1; the encoder faults, a push
// and an amplifier loss must say which joint. A payload's joint is optional: its theta says
// everything.
void check_required_keys(Reader& r, const YAML::Node& f, const std::string& ip,
                         const std::string& kind, InjectedFaultKind k) {
  std::vector<const char*> required{"at_s"};
  if (k == InjectedFaultKind::kEncoderGlitch) required = {"at_s", "joint", "counts"};
  if (k == InjectedFaultKind::kEncoderFreeze) required = {"at_s", "joint"};
  if (k == InjectedFaultKind::kExternalTorque)
    required = {"at_s", "joint", "torque_V", "duration_s"};
  if (k == InjectedFaultKind::kPayload) required = {"at_s", "theta"};
  if (k == InjectedFaultKind::kAmplifierLoss) required = {"at_s", "joint", "gain"};
  for (const char* key : required) {
    if (!f[key].IsDefined()) {
      r.error(f.Mark(), ip + "." + key, std::string("missing (required for ") + kind + ")");
    }
  }
}

// The values: at_s [s], joint (1 or 2), and an encoder glitch's jump in counts.
void read_fault_values(Reader& r, const YAML::Node& f, const std::string& ip, int counts_per_rev,
                       InjectedFault& fault) {
  fault.at_s = -1.0;
  r.number(
      f, ip, "at_s", fault.at_s, [](double v) { return v >= 0.0 && v <= 1e6; },
      "a time in [0, 1e6] s after entering Running");
  int joint = 1;
  r.integer(
      f, ip, "joint", joint, [](long long v) { return v == 1 || v == 2; }, "a joint, 1 or 2");
  fault.joint = joint - 1;
  if (fault.kind == InjectedFaultKind::kEncoderGlitch) {
    int counts = 0;
    r.integer(
        f, ip, "counts", counts,
        [](long long v) { return v != 0 && v >= -(1ll << 24) && v <= (1ll << 24); },
        "a non-zero jump in counts, |counts| <= 16777216");
    fault.counts = counts;
    if (counts_per_rev == 0 && f["counts"].IsDefined()) {
      r.error(f["counts"].Mark(), ip + ".counts",
              "an encoder glitch needs a quantised encoder, but plant.counts_per_rev is 0");
    }
  }
}

// The values of the loads on the arm: a push's torque [V] and duration [s], a payload's theta
// (an arm, as plant.theta must be), an amplifier's remaining gain.
void read_load_values(Reader& r, const YAML::Node& f, const std::string& ip, InjectedFault& fault) {
  if (fault.kind == InjectedFaultKind::kExternalTorque) {
    r.number(
        f, ip, "torque_V", fault.torque_V,
        [](double v) { return v != 0.0 && std::abs(v) <= kMaxExternalTorqueV; },
        "a non-zero torque in [-20, 20] V (the model's volt units, added after the D/A)");
    r.number(
        f, ip, "duration_s", fault.duration_s, [](double v) { return v > 0.0 && v <= 1e6; },
        "a duration in (0, 1e6] s");
  } else if (fault.kind == InjectedFaultKind::kAmplifierLoss) {
    r.number(
        f, ip, "gain", fault.gain, [](double v) { return v >= 0.0 && v <= 1.0; },
        "a fraction of the command in [0, 1] (0: the phase is lost)");
  } else if (fault.kind == InjectedFaultKind::kPayload) {
    r.numbers<12>(
        f, ip, "theta", fault.theta, [](double v) { return std::isfinite(v); },
        "numbers (Table 1's theta_1..12 with the mass on)");
    for (const std::string& problem : physical_theta_problems(fault.theta)) {
      r.error(f["theta"].Mark(), ip + ".theta", problem);
    }
  }
}

// One {kind, at_s, ...} mapping into out; nothing added if it is not a mapping or has no kind.
void read_fault(Reader& r, const YAML::Node& f, const std::string& ip, int counts_per_rev,
                std::vector<InjectedFault>& out) {
  if (!f.IsMap()) {
    r.error(f.Mark(), ip, "expected a mapping {kind: ..., at_s: ...}, got " + render(f));
    return;
  }
  const YAML::Node kn = f["kind"];
  if (!kn.IsDefined()) {
    r.error(f.Mark(), ip + ".kind",
            "missing (one of encoder_glitch | encoder_freeze | dac_write_fail | "
            "corrupt_parameter | external_torque | payload | amplifier_loss)");
    return;
  }
  std::string kind;
  r.choice(f, ip, "kind",
           {"encoder_glitch", "encoder_freeze", "dac_write_fail", "corrupt_parameter",
            "external_torque", "payload", "amplifier_loss"},
           kind);
  if (kind.empty()) return;
  InjectedFault fault;
  std::set<std::string> keys{"kind", "at_s"};
  kind_and_keys(kind, fault, keys);
  r.section(f, ip, keys);
  check_required_keys(r, f, ip, kind, fault.kind);
  read_fault_values(r, f, ip, counts_per_rev, fault);
  read_load_values(r, f, ip, fault);
  out.push_back(fault);
}

}  // namespace

// plant.faults: a list of {kind, at_s, ...} mappings, each checked in place. Each kind admits
// only its own keys, so a `counts` on a freeze is an error rather than silently ignored.
void read_faults(Reader& r, const YAML::Node& n, const std::string& p, const HalConfig& hal,
                 int counts_per_rev, std::vector<InjectedFault>& out) {
  if (!check_fault_list(r, n, p, hal)) return;
  for (std::size_t i = 0; i < n.size(); ++i) {
    read_fault(r, n[i], p + "[" + std::to_string(i) + "]", counts_per_rev, out);
  }
}

void read_waypoints(Reader& r, const YAML::Node& n, const std::string& path,
                    std::vector<Vec2>& points) {
  constexpr std::size_t kMaxPoints = 1000;
  if (!n.IsSequence() || n.size() < 2 || n.size() > kMaxPoints) {
    r.error(n.Mark(), path, "expected a list of 2..1000 points [x, y] in metres, got " + render(n));
    return;
  }
  std::vector<Vec2> out;
  out.reserve(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) {
    std::vector<double> xy;
    if (!r.number_list(
            n[i], path + "[" + std::to_string(i) + "]", 2, 2, xy, [](double) { return true; },
            "coordinates [m]"))
      return;
    out.emplace_back(xy[0], xy[1]);
  }
  points = std::move(out);
}

void read_joint_fourier(Reader& r, const YAML::Node& n, const std::string& path,
                        JointFourierParams& out) {
  if (!r.section(n, path, {"base_hz", "offset_deg", "sin_deg", "cos_deg"})) return;
  constexpr double kDeg = M_PI / 180.0;
  JointFourierParams p;
  r.number(
      n, path, "base_hz", p.base_hz, [](double v) { return v > 0.0 && v <= 50.0; },
      "a frequency in (0, 50] Hz");
  Vec2 offset_deg = p.offset_rad / kDeg;
  r.vec2(
      n, path, "offset_deg", offset_deg, [](double) { return true; }, "angles [deg]");
  p.offset_rad = offset_deg * kDeg;
  for (const char* key : {"sin_deg", "cos_deg"}) {
    const YAML::Node list = n[key];
    if (!list.IsDefined()) continue;
    const std::string kp = path + "." + key;
    if (!list.IsSequence() || list.size() != 2) {
      r.error(list.Mark(), kp,
              "expected two lists (joint 1, joint 2) of coefficients [deg], got " + render(list));
      continue;
    }
    auto& dst = std::string(key) == "sin_deg" ? p.sin_rad : p.cos_rad;
    for (std::size_t j = 0; j < 2; ++j) {
      std::vector<double> c;
      if (!r.number_list(
              list[j], kp + "[" + std::to_string(j) + "]", 0, 16, c,
              [](double v) { return std::abs(v) <= 360.0; }, "coefficients in [-360, 360] deg"))
        continue;
      for (double& v : c) v *= kDeg;
      dst[j] = std::move(c);
    }
  }
  out = std::move(p);
}

}  // namespace armctl::config_yaml
