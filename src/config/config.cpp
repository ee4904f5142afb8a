#include "config/config.h"

#include <grp.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "config/input_file.h"
#include "model/dynamics.h"
#include "model/kinematics.h"

namespace armctl {

std::string fnv1a_hex(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

namespace {

constexpr double kDeg = M_PI / 180.0;

// Renders a node compactly for "got ..." in messages.
std::string render(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsScalar()) {
    // A quoted scalar shows its quotes: "80" where a number belongs is a string.
    return n.Tag() == "?" ? n.Scalar() : "\"" + n.Scalar() + "\" (a quoted string)";
  }
  std::string out;
  if (n.IsSequence()) {
    out = "[";
    for (std::size_t i = 0; i < n.size(); ++i) out += (i ? ", " : "") + render(n[i]);
    return out + "]";
  }
  out = "{";
  bool first = true;
  for (const auto& kv : n) {
    out += (first ? "" : ", ") + kv.first.Scalar() + ": " + render(kv.second);
    first = false;
  }
  return out + "}";
}

// Counts the documents a parser step sees, and where the second begins; builds nothing.
struct DocumentCounter final : YAML::EventHandler {
  int documents = 0;
  YAML::Mark second_start;
  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents == 2) second_start = mark;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

// Walks the document against the schema, collecting every error with its position.
class Reader {
 public:
  Reader(std::string file, std::vector<std::string>& errors)
      : file_(std::move(file)), errors_(errors) {}

  void error(const YAML::Mark& m, const std::string& path, const std::string& what) {
    std::ostringstream os;
    os << file_ << ':' << (m.line + 1) << ':' << (m.column + 1) << ": " << path << ": " << what;
    // Quoted values come from the file: no control character reaches a terminal or a log.
    errors_.push_back(printable(os.str()));
  }

  // A mapping with only the listed keys. Returns false (after reporting) if n is not a map.
  bool section(const YAML::Node& n, const std::string& path, const std::set<std::string>& keys) {
    if (!n.IsMap()) {
      error(n.Mark(), path, "expected a mapping, got " + render(n));
      return false;
    }
    std::set<std::string> seen;
    for (const auto& kv : n) {
      const std::string key = kv.first.Scalar();
      if (!keys.count(key)) {
        std::string known;
        for (const auto& k : keys) known += (known.empty() ? "" : ", ") + k;
        error(kv.first.Mark(), join(path, key), "unknown key (known keys: " + known + ")");
      } else if (!seen.insert(key).second) {
        // yaml-cpp keeps the first of duplicate keys and silently drops the rest.
        error(kv.first.Mark(), join(path, key), "duplicate key (only one is allowed)");
      }
    }
    return true;
  }

  // The root's own path is "(document)"; its keys are named plainly ("loop", not
  // "(document).loop").
  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() || path == "(document)" ? key : path + "." + key;
  }

  // Optional number; out keeps its default when the key is absent.
  void number(const YAML::Node& parent, const std::string& path, const char* key, double& out,
              const std::function<bool(double)>& ok, const char* expected) {
    const YAML::Node n = parent[key];
    if (!n.IsDefined()) return;
    double v;
    if (!as_double(n, v) || !ok(v)) {
      error(n.Mark(), join(path, key), std::string("expected ") + expected + ", got " + render(n));
      return;
    }
    out = v;
  }

  void integer(const YAML::Node& parent, const std::string& path, const char* key, int& out,
               const std::function<bool(long long)>& ok, const char* expected) {
    const YAML::Node n = parent[key];
    if (!n.IsDefined()) return;
    long long v;
    if (!as_int(n, v) || !ok(v)) {
      error(n.Mark(), join(path, key), std::string("expected ") + expected + ", got " + render(n));
      return;
    }
    out = static_cast<int>(v);
  }

  void boolean(const YAML::Node& parent, const std::string& path, const char* key, bool& out) {
    const YAML::Node n = parent[key];
    if (!n.IsDefined()) return;
    // YAML 1.2's true and false only: yaml-cpp would also take the YAML 1.1 words (yes, no,
    // on, off, y, n), which read as strings elsewhere and are easy to write by mistake.
    const std::string& w = n.IsScalar() ? n.Scalar() : std::string();
    if (plain(n) && (w == "true" || w == "True" || w == "TRUE")) {
      out = true;
    } else if (plain(n) && (w == "false" || w == "False" || w == "FALSE")) {
      out = false;
    } else {
      error(n.Mark(), join(path, key), "expected true or false, got " + render(n));
    }
  }

  void string(const YAML::Node& parent, const std::string& path, const char* key,
              std::string& out) {
    const YAML::Node n = parent[key];
    if (!n.IsDefined()) return;
    if (!n.IsScalar()) {
      error(n.Mark(), join(path, key), "expected a string, got " + render(n));
      return;
    }
    out = n.Scalar();
  }

  // One of the listed words.
  void choice(const YAML::Node& parent, const std::string& path, const char* key,
              const std::vector<std::string>& words, std::string& out) {
    const YAML::Node n = parent[key];
    if (!n.IsDefined()) return;
    if (n.IsScalar()) {
      for (const auto& w : words)
        if (n.Scalar() == w) {
          out = w;
          return;
        }
    }
    std::string list;
    for (const auto& w : words) list += (list.empty() ? "" : " | ") + w;
    error(n.Mark(), join(path, key), "expected one of " + list + ", got " + render(n));
  }
  // One of the listed words, as the enum value paired with it: the choice is parsed here once.
  template <typename E>
  void choice(const YAML::Node& parent, const std::string& path, const char* key,
              const std::vector<std::pair<std::string, E>>& words, E& out) {
    std::vector<std::string> names;
    names.reserve(words.size());
    for (const auto& w : words) names.push_back(w.first);
    std::string word;
    choice(parent, path, key, names, word);
    for (const auto& w : words)
      if (w.first == word) out = w.second;
  }

  // A fixed-size list of numbers, each passing ok.
  template <std::size_t N>
  void numbers(const YAML::Node& parent, const std::string& path, const char* key,
               std::array<double, N>& out, const std::function<bool(double)>& ok,
               const char* what) {
    const YAML::Node n = parent[key];
    if (!n.IsDefined()) return;
    std::array<double, N> v{};
    bool good = n.IsSequence() && n.size() == N;
    for (std::size_t i = 0; good && i < N; ++i) good = as_double(n[i], v[i]) && ok(v[i]);
    if (!good) {
      error(n.Mark(), join(path, key),
            "expected " + std::to_string(N) + " " + what + ", got " + render(n));
      return;
    }
    out = v;
  }

  void vec2(const YAML::Node& parent, const std::string& path, const char* key, Vec2& out,
            const std::function<bool(double)>& ok, const char* what) {
    std::array<double, 2> a{out(0), out(1)};
    numbers<2>(parent, path, key, a, ok, what);
    out << a[0], a[1];
  }

  const std::string& file() const { return file_; }

 private:
  // A number or a boolean is written plainly: "80" in quotes is a string, and a string where a
  // number belongs is a mistake to name, not to guess at (yaml-cpp tags a plain scalar "?").
  static bool plain(const YAML::Node& n) { return n.IsScalar() && n.Tag() == "?"; }
  static bool as_double(const YAML::Node& n, double& v) {
    if (!plain(n)) return false;
    // yaml-cpp accepts "1e-3", ".inf", ".nan"; a configuration must be finite.
    if (!YAML::convert<double>::decode(n, v)) return false;
    return std::isfinite(v);
  }
  static bool as_int(const YAML::Node& n, long long& v) {
    if (!plain(n)) return false;
    try {
      std::size_t used = 0;
      // Base 10: base 0 would read "02000" as octal 1024 and accept "0x10".
      v = std::stoll(n.Scalar(), &used, 10);
      return used == n.Scalar().size();
    } catch (const std::exception&) {
      return false;
    }
  }

  std::string file_;
  std::vector<std::string>& errors_;
};

const auto kPositive = [](double v) { return v > 0.0; };
const auto kNonNegative = [](double v) { return v >= 0.0; };
const auto kAny = [](double) { return true; };

void read_gains(Reader& r, const YAML::Node& root, ControllerConfig& c, double period_s) {
  const YAML::Node n = root["controller"];
  if (!n.IsDefined()) return;
  const std::string p = "controller";
  if (!r.section(n, p, {"type", "synthetic_velocity", "inverse_dynamics"})) return;
  std::string type = to_string(c.type);
  r.choice(n, p, "type", {"synthetic-velocity", "inverse-dynamics"}, type);
  (void)parse_controller_kind(type.c_str(), c.type);

  const YAML::Node sv = n["synthetic_velocity"];
  if (sv.IsDefined() && r.section(sv, p + ".synthetic_velocity", {"Kp", "Ki", "A", "Ko"})) {
    const std::string q = p + ".synthetic_velocity";
    r.vec2(sv, q, "Kp", c.synthetic_velocity.kp, kPositive, "positive numbers [V s/rad]");
    r.vec2(sv, q, "Ki", c.synthetic_velocity.ki, kPositive, "positive numbers [V/rad]");
    r.vec2(sv, q, "Ko", c.synthetic_velocity.ko, kPositive, "positive numbers [1/s]");
    // The forward-Euler filter x[k+1] = (1 - aT) x[k] + ... is stable only for 0 < aT < 2.
    const double a_max = 2.0 / period_s;
    char what[96];
    std::snprintf(what, sizeof what, "numbers a with 0 < a T < 2, i.e. 0 < a < %g [1/s]", a_max);
    r.vec2(
        sv, q, "A", c.synthetic_velocity.a, [a_max](double v) { return v > 0.0 && v < a_max; },
        what);
  }
  const YAML::Node id = n["inverse_dynamics"];
  if (id.IsDefined() && r.section(id, p + ".inverse_dynamics", {"Kp", "Kv"})) {
    const std::string q = p + ".inverse_dynamics";
    r.vec2(id, q, "Kp", c.inverse_dynamics.kp, kPositive, "positive numbers [1/s^2]");
    r.vec2(id, q, "Kv", c.inverse_dynamics.kv, kPositive, "positive numbers [1/s]");
  }
}

// Returns false if n is not a mapping. `extra` admits the keys the caller reads itself (the
// encoders' counts_per_rev and q0_deg, the D/As' limit_V), so that the channel is checked in
// place and its errors keep their positions.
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

// q0_given[i]: encoders[i].q0_deg was in the file (else plant.q0_deg is filled in later).
void read_hal(Reader& r, const YAML::Node& root, HalConfig& h, std::array<bool, 2>& q0_given) {
  const YAML::Node n = root["hal"];
  if (!n.IsDefined()) return;
  if (!r.section(n, "hal", {"backend", "comedi"})) return;
  r.choice<HalBackend>(n, "hal", "backend",
                       {{"sim", HalBackend::kSim}, {"comedi", HalBackend::kComedi}}, h.backend);
  const YAML::Node c = n["comedi"];
  if (!c.IsDefined()) return;
  const std::string p = "hal.comedi";
  if (!r.section(c, p, {"device", "board", "encoders", "dacs", "enable", "heartbeat"})) return;
  r.string(c, p, "device", h.comedi.device);
  r.choice<ComediBoard>(c, p, "board",
                        {{"s626", ComediBoard::kS626}, {"generic", ComediBoard::kGeneric}},
                        h.comedi.board);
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
        if (!read_comedi_channel(r, l[i], ip, h.comedi.encoders[i], false, true,
                                 {"counts_per_rev", "q0_deg"}))
          continue;
        r.integer(
            l[i], ip, "counts_per_rev", h.comedi.encoder_counts_per_rev[i],
            [](long long v) { return v > 0 && v <= 1 << 24; }, "a positive count");
        q0_given[i] = l[i]["q0_deg"].IsDefined();
        r.number(l[i], ip, "q0_deg", h.comedi.encoder_q0_deg[i], kAny,
                 "a joint angle [deg] (the angle at the preload count)");
      } else {
        if (!read_comedi_channel(r, l[i], ip, h.comedi.dacs[i], true, true, {"limit_V"})) continue;
        r.number(
            l[i], ip, "limit_V", h.comedi.dac_limit_V[i],
            [](double v) { return v > 0.0 && v <= 100.0; },
            "a voltage in (0, 100] [V] (the output's |u| clamp)");
      }
    }
  }
  const YAML::Node e = c["enable"];
  if (e.IsDefined()) {
    h.comedi.has_enable = true;
    read_comedi_channel(r, e, p + ".enable", h.comedi.enable, false, false);
  }
  const YAML::Node hb = c["heartbeat"];
  if (hb.IsDefined()) {
    h.comedi.has_heartbeat = true;
    read_comedi_channel(r, hb, p + ".heartbeat", h.comedi.heartbeat, false, false);
  }
}

// plant.faults: a list of {kind, at_s, ...} mappings, each checked in place. Each kind admits
// only its own keys, so a `counts` on a freeze is an error rather than silently ignored.
void read_faults(Reader& r, const YAML::Node& n, const std::string& p, const HalConfig& hal,
                 int counts_per_rev, std::vector<InjectedFault>& out) {
  if (!n.IsSequence()) {
    r.error(
        n.Mark(), p,
        "expected a list of faults like {kind: encoder_glitch, at_s: 2.0, ...}, got " + render(n));
    return;
  }
  if (hal.backend != HalBackend::kSim) {
    // Injected faults belong to the simulated plant; on the rig they must never be active.
    r.error(n.Mark(), p,
            "fault injection is for the sim backend only, but hal.backend is " +
                std::string(to_string(hal.backend)));
    return;
  }
  if (n.size() > kMaxInjectedFaults) {
    r.error(n.Mark(), p,
            "expected at most " + std::to_string(kMaxInjectedFaults) + " faults, got " +
                std::to_string(n.size()));
    return;
  }
  for (std::size_t i = 0; i < n.size(); ++i) {
    const YAML::Node f = n[i];
    const std::string ip = p + "[" + std::to_string(i) + "]";
    if (!f.IsMap()) {
      r.error(f.Mark(), ip, "expected a mapping {kind: ..., at_s: ...}, got " + render(f));
      continue;
    }
    const YAML::Node kn = f["kind"];
    if (!kn.IsDefined()) {
      r.error(f.Mark(), ip + ".kind",
              "missing (one of encoder_glitch | encoder_freeze | dac_write_fail | "
              "corrupt_parameter)");
      continue;
    }
    std::string kind;
    r.choice(f, ip, "kind",
             {"encoder_glitch", "encoder_freeze", "dac_write_fail", "corrupt_parameter"}, kind);
    if (kind.empty()) continue;
    InjectedFault fault;
    std::set<std::string> keys{"kind", "at_s"};
    if (kind == "encoder_glitch") {
      fault.kind = InjectedFaultKind::kEncoderGlitch;
      keys.insert({"joint", "counts"});
    } else if (kind == "encoder_freeze") {
      fault.kind = InjectedFaultKind::kEncoderFreeze;
      keys.insert("joint");
    } else if (kind == "dac_write_fail") {
      fault.kind = InjectedFaultKind::kDacWriteFail;
    } else {
      fault.kind = InjectedFaultKind::kCorruptParameter;
      keys.insert("joint");
    }
    r.section(f, ip, keys);
    // corrupt_parameter's joint defaults to 1; the encoder faults must say which joint.
    std::vector<const char*> required{"at_s"};
    if (fault.kind == InjectedFaultKind::kEncoderGlitch) required = {"at_s", "joint", "counts"};
    if (fault.kind == InjectedFaultKind::kEncoderFreeze) required = {"at_s", "joint"};
    for (const char* key : required) {
      if (!f[key].IsDefined()) {
        r.error(f.Mark(), ip + "." + key, std::string("missing (required for ") + kind + ")");
      }
    }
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
    out.push_back(fault);
  }
}

void read_plant(Reader& r, const YAML::Node& root, PlantConfig& pl, const ThetaVector& model,
                const HalConfig& hal) {
  pl.theta = model;
  const YAML::Node n = root["plant"];
  if (!n.IsDefined()) return;
  const std::string p = "plant";
  if (!r.section(n, p,
                 {"theta", "q0_deg", "substeps", "counts_per_rev", "encoder_phase", "noise_std_rad",
                  "noise_seed", "faults"}))
    return;
  r.numbers<12>(n, p, "theta", pl.theta, kPositive, "positive numbers (Table 1, theta_1..12)");
  r.vec2(n, p, "q0_deg", pl.q0_deg, kAny, "numbers [deg]");
  r.integer(
      n, p, "substeps", pl.substeps, [](long long v) { return v >= 1 && v <= 1000; },
      "an integer 1..1000");
  r.integer(
      n, p, "counts_per_rev", pl.counts_per_rev, [](long long v) { return v >= 0 && v <= 1 << 24; },
      "a count 0..16777216 (0: exact positions)");
  r.vec2(
      n, p, "encoder_phase", pl.encoder_phase, [](double v) { return v >= 0.0 && v < 1.0; },
      "phases in [0, 1)");
  r.number(n, p, "noise_std_rad", pl.noise_std_rad, kNonNegative, "a non-negative number [rad]");
  int seed = static_cast<int>(pl.noise_seed);
  r.integer(
      n, p, "noise_seed", seed, [](long long v) { return v >= 0 && v < (1ll << 31); },
      "a non-negative integer");
  pl.noise_seed = static_cast<std::uint64_t>(seed);
  if (const YAML::Node f = n["faults"]; f.IsDefined()) {
    read_faults(r, f, p + ".faults", hal, pl.counts_per_rev, pl.faults);
  }
}

void read_limits(Reader& r, const YAML::Node& root, LimitsConfig& l) {
  const YAML::Node n = root["limits"];
  if (!n.IsDefined()) return;
  const std::string p = "limits";
  if (!r.section(n, p,
                 {"u_max_V", "u_policy", "q_min_deg", "q_max_deg", "workspace_r_min_m",
                  "workspace_r_max_m", "det_j_min_m2", "max_joint_speed_rad_s", "encoder_frozen_s",
                  "encoder_frozen_u_V"}))
    return;
  r.vec2(
      n, p, "u_max_V", l.u_max_V, [](double v) { return v > 0.0 && v <= 10.0; },
      "voltages in (0, 10] (the D/A range is +-10 V)");
  std::string policy = l.u_policy == VoltagePolicy::kFault ? "fault" : "saturate";
  r.choice(n, p, "u_policy", {"saturate", "fault"}, policy);
  l.u_policy = policy == "fault" ? VoltagePolicy::kFault : VoltagePolicy::kSaturate;
  r.vec2(n, p, "q_min_deg", l.q_min_deg, kAny, "numbers [deg]");
  r.vec2(n, p, "q_max_deg", l.q_max_deg, kAny, "numbers [deg]");
  r.number(n, p, "workspace_r_min_m", l.workspace_r_min_m, kNonNegative, "a distance >= 0 [m]");
  r.number(n, p, "workspace_r_max_m", l.workspace_r_max_m, kPositive, "a distance > 0 [m]");
  r.number(n, p, "det_j_min_m2", l.det_j_min_m2, kPositive, "a positive number [m^2]");
  r.number(n, p, "max_joint_speed_rad_s", l.max_joint_speed_rad_s, kPositive,
           "a positive speed [rad/s]");
  r.number(
      n, p, "encoder_frozen_s", l.encoder_frozen_s, [](double v) { return v > 0.0 && v <= 60.0; },
      "a duration in (0, 60] s");
  r.number(
      n, p, "encoder_frozen_u_V", l.encoder_frozen_u_V,
      [](double v) { return v > 0.0 && v <= 10.0; }, "a voltage in (0, 10] V");
}

// Cross-field checks, once every field has been read.
// Can the arm follow the circle at all? Over one lap (1 mrad of phase apart), through the
// inverse kinematics (50)-(52) and the model's inverse dynamics (55) without feedback: the
// joint speeds must stay below limits.max_joint_speed_rad_s (faster is what an encoder glitch
// looks like) and the feedforward voltage below 90 % of limits.u_max_V (the rest is for
// feedback). A refusal names the time, the joint, the value and the limit.
void check_circle_feasible(Reader& r, const YAML::Node& root, const Config& c) {
  const YAML::Node n = root["trajectory"];
  const YAML::Mark mark = n.IsDefined() ? n.Mark() : root.Mark();
  const Kinematics kin(c.model);
  const Dynamics dyn(c.model.theta);
  const CircleTrajectory circle(c.trajectory);
  const double lap_s = 2.0 * M_PI * c.trajectory.radius_m / c.trajectory.speed_mps;
  constexpr double kFeedforwardShare = 0.9;
  char buf[200];
  for (int k = 0; k < 6284; ++k) {
    const double t = lap_s * k / 6284.0;
    const CartesianReference ref = circle.at(t);
    JointReference jr;
    if (!joint_reference(kin, ref.y, ref.ydot, ref.yddot, jr)) continue;  // reach: checked above
    const Vec2 u = dyn.inertia(jr.q) * jr.qddot + dyn.nonlinear_terms(jr.q, jr.qdot);
    for (int i = 0; i < 2; ++i) {
      const double speed = std::abs(jr.qdot(i));  // [rad/s]
      const double volts = std::abs(u(i));        // [V]
      if (speed > c.limits.max_joint_speed_rad_s) {
        std::snprintf(buf, sizeof buf,
                      "at t = %.3f s joint %d speed %.3g rad/s exceeds "
                      "limits.max_joint_speed_rad_s = %.3g rad/s (trajectory.speed_mps too high)",
                      t, i + 1, speed, c.limits.max_joint_speed_rad_s);
        r.error(mark, "trajectory", buf);
        return;
      }
      if (!(volts <= kFeedforwardShare * c.limits.u_max_V(i))) {
        std::snprintf(buf, sizeof buf,
                      "at t = %.3f s joint %d needs %.3g V by the model's inverse dynamics, over "
                      "90 %% of limits.u_max_V = %.3g V (trajectory.speed_mps too high)",
                      t, i + 1, volts, c.limits.u_max_V(i));
        r.error(mark, "trajectory", buf);
        return;
      }
    }
  }
}

void validate_whole(Reader& r, const YAML::Node& root, const Config& c) {
  const auto mark_of = [&](const char* section) {
    const YAML::Node n = root[section];
    return n.IsDefined() ? n.Mark() : root.Mark();
  };
  const Kinematics kin(c.model);
  const auto& l = c.limits;
  for (int i = 0; i < 2; ++i) {
    if (l.q_min_deg(i) >= l.q_max_deg(i)) {
      r.error(mark_of("limits"), "limits.q_min_deg",
              "expected q_min_deg < q_max_deg for joint " + std::to_string(i + 1));
    }
  }
  if (l.workspace_r_min_m >= l.workspace_r_max_m) {
    r.error(mark_of("limits"), "limits.workspace_r_min_m",
            "expected workspace_r_min_m < workspace_r_max_m");
  }
  // The whole circle must be reachable, inside the workspace limits and away from singular
  // postures: sample it finely (the extremes of |y| and of det J lie on it, 1 mrad apart).
  const CircleTrajectory circle(c.trajectory);
  // |y| along the circle spans [| |centre| - r0 |, |centre| + r0].
  const double c_norm = c.trajectory.centre_m.norm();
  const double r_lo = std::abs(c_norm - c.trajectory.radius_m);
  const double r_hi = c_norm + c.trajectory.radius_m;
  if (c.trajectory.radius_m >= c_norm) {
    // Around (or through) the base axis joint 1 turns a full revolution per lap: the inverse
    // kinematics (50) jumps by 2 pi and the measured q1 leaves any joint limit.
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the circle (radius %.4f m) encloses the base axis (|centre_m| = %.4f m); "
                  "joint 1 would turn without bound",
                  c.trajectory.radius_m, c_norm);
    r.error(mark_of("trajectory"), "trajectory", buf);
    return;
  }
  if (r_hi > kin.reach_max() || r_lo < kin.reach_min()) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the circle spans |y| in [%.4f, %.4f] m, outside the reach [%.4f, %.4f] m", r_lo,
                  r_hi, kin.reach_min(), kin.reach_max());
    r.error(mark_of("trajectory"), "trajectory", buf);
    return;
  }
  if (r_hi > l.workspace_r_max_m || r_lo < l.workspace_r_min_m) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the circle spans |y| in [%.4f, %.4f] m, outside limits.workspace [%.4f, %.4f] m",
                  r_lo, r_hi, l.workspace_r_min_m, l.workspace_r_max_m);
    r.error(mark_of("trajectory"), "trajectory", buf);
  }
  double det_min = 1e9;
  bool out_of_joint_limits = false;
  for (int k = 0; k < 6284; ++k) {
    const double phase = k * 1e-3;  // [rad] along the circle
    const Vec2 y =
        c.trajectory.centre_m + c.trajectory.radius_m * Vec2(std::sin(phase), std::cos(phase));
    Vec2 q;
    if (!kin.inverse(y, q)) continue;
    det_min = std::min(det_min, std::abs(kin.jacobian_det(q)));
    const Vec2 q_deg = q / kDeg;
    for (int i = 0; i < 2; ++i) {
      const double wrapped = std::remainder(q_deg(i), 360.0);
      if (wrapped < l.q_min_deg(i) || wrapped > l.q_max_deg(i)) out_of_joint_limits = true;
    }
  }
  if (det_min < l.det_j_min_m2) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the circle comes within |det J| = %.3g m^2 of a singular posture, below "
                  "limits.det_j_min_m2 = %.3g",
                  det_min, l.det_j_min_m2);
    r.error(mark_of("trajectory"), "trajectory", buf);
  }
  if (out_of_joint_limits) {
    r.error(mark_of("trajectory"), "trajectory",
            "the circle needs joint angles outside limits.q_min_deg/q_max_deg");
  }
  if (det_min >= l.det_j_min_m2 && !out_of_joint_limits) check_circle_feasible(r, root, c);
  // The start posture must itself be within the limits, or the loop faults on its first tick.
  // On the rig it is where the counters were preloaded (hal.comedi.encoders[].q0_deg).
  const bool rig = c.hal.backend == HalBackend::kComedi;
  const Vec2 q0 = rig ? Vec2(c.hal.comedi.encoder_q0_deg[0], c.hal.comedi.encoder_q0_deg[1]) * kDeg
                      : Vec2(c.plant.q0_deg * kDeg);
  const double r0 = kin.forward(q0).norm();
  if (r0 < l.workspace_r_min_m || r0 > l.workspace_r_max_m ||
      std::abs(kin.jacobian_det(q0)) < l.det_j_min_m2) {
    r.error(mark_of(rig ? "hal" : "plant"), rig ? "hal.comedi.encoders.q0_deg" : "plant.q0_deg",
            "the start posture lies outside limits.workspace or near a singular posture");
  }
  (void)circle;
}

}  // namespace

ConfigResult parse_config(const std::string& text, const std::string& name) {
  ConfigResult result;
  Reader r(name, result.errors);
  YAML::Node root;
  try {
    // A second document is an error: yaml-cpp's Load() would silently ignore it. Counted with
    // at most two parser steps, not LoadAll(), which loops forever on some malformed inputs
    // (found by the config fuzzer).
    std::istringstream stream(text);
    YAML::Parser parser(stream);
    DocumentCounter counter;
    if (parser.HandleNextDocument(counter) && parser.HandleNextDocument(counter) &&
        counter.documents > 1) {
      r.error(counter.second_start, "(document)",
              "a second YAML document (after ---); a config file holds exactly one");
      return result;
    }
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    r.error(e.mark, "(document)", "YAML syntax error: " + e.msg);
    return result;
  }
  if (!root.IsDefined() || root.IsNull()) {
    r.error(YAML::Mark(), "(document)", "the file is empty; expected a mapping of sections");
    return result;
  }
  auto cfg = std::make_shared<Config>();
  cfg->source_path = name;
  cfg->hash = fnv1a_hex(text);
  cfg->text = text;
  try {
    if (!r.section(root, "(document)",
                   {"loop", "run", "hal", "model", "plant", "controller", "trajectory", "limits",
                    "telemetry", "blackbox", "socket"}))
      return result;

    if (const YAML::Node n = root["loop"];
        n.IsDefined() &&
        r.section(n, "loop",
                  {"period_s", "priority", "cpu", "realtime", "overrun_limit", "stall_limit_ms"})) {
      r.number(
          n, "loop", "period_s", cfg->loop.period_s, [](double v) { return v >= 1e-5 && v <= 0.1; },
          "a period in [1e-5, 0.1] s");
      r.integer(
          n, "loop", "priority", cfg->loop.priority, [](long long v) { return v >= 1 && v <= 99; },
          "a SCHED_FIFO priority 1..99");
      if (const YAML::Node c = n["cpu"]; c.IsDefined() && c.IsScalar() && c.Scalar() == "auto") {
        cfg->loop.cpu = LoopConfig::kCpuAuto;
      } else {
        r.integer(
            n, "loop", "cpu", cfg->loop.cpu, [](long long v) { return v >= -1 && v < 1024; },
            "auto, a CPU index, or -1 for no pinning");
      }
      std::string rt = cfg->loop.realtime == RealtimePolicy::kEnforce ? "enforce" : "warn";
      r.choice(n, "loop", "realtime", {"enforce", "warn"}, rt);
      cfg->loop.realtime = rt == "enforce" ? RealtimePolicy::kEnforce : RealtimePolicy::kWarn;
      r.integer(
          n, "loop", "overrun_limit", cfg->loop.overrun_limit,
          [](long long v) { return v >= 1 && v <= 1000; }, "an integer 1..1000");
      r.number(
          n, "loop", "stall_limit_ms", cfg->loop.stall_limit_ms,
          [](double v) { return v >= 1.0 && v <= 10000.0; }, "a duration in [1, 10000] ms");
    }
    if (const YAML::Node n = root["run"];
        n.IsDefined() && r.section(n, "run", {"autostart", "stop_ramp_s", "reload_on_change"})) {
      r.boolean(n, "run", "autostart", cfg->run.autostart);
      r.boolean(n, "run", "reload_on_change", cfg->run.reload_on_change);
      r.number(
          n, "run", "stop_ramp_s", cfg->run.stop_ramp_s,
          [](double v) { return v >= 0.0 && v <= 5.0; }, "a duration in [0, 5] s");
    }
    std::array<bool, 2> q0_given{false, false};
    read_hal(r, root, cfg->hal, q0_given);
    if (const YAML::Node n = root["model"];
        n.IsDefined() && r.section(n, "model", {"l1_m", "l2_m", "theta"})) {
      r.number(n, "model", "l1_m", cfg->model.l1_m, kPositive, "a positive length [m]");
      r.number(n, "model", "l2_m", cfg->model.l2_m, kPositive, "a positive length [m]");
      r.numbers<12>(n, "model", "theta", cfg->model.theta, kPositive,
                    "positive numbers (Table 1, theta_1..12)");
    }
    read_plant(r, root, cfg->plant, cfg->model.theta, cfg->hal);
    for (std::size_t i = 0; i < 2; ++i) {
      if (!q0_given[i]) cfg->hal.comedi.encoder_q0_deg[i] = cfg->plant.q0_deg(static_cast<int>(i));
    }
    read_gains(r, root, cfg->controller, cfg->loop.period_s);
    if (const YAML::Node n = root["trajectory"];
        n.IsDefined() && r.section(n, "trajectory", {"centre_m", "radius_m", "speed_mps"})) {
      r.vec2(n, "trajectory", "centre_m", cfg->trajectory.centre_m, kAny, "numbers [m]");
      r.number(n, "trajectory", "radius_m", cfg->trajectory.radius_m, kPositive,
               "a positive radius [m]");
      r.number(n, "trajectory", "speed_mps", cfg->trajectory.speed_mps, kPositive,
               "a positive speed [m/s]");
    }
    read_limits(r, root, cfg->limits);
    if (const YAML::Node n = root["telemetry"];
        n.IsDefined() && r.section(n, "telemetry", {"path", "decimation", "max_mb", "keep"})) {
      r.string(n, "telemetry", "path", cfg->telemetry.path);
      r.integer(
          n, "telemetry", "decimation", cfg->telemetry.decimation,
          [](long long v) { return v >= 1 && v <= 1000000; }, "an integer >= 1");
      r.integer(
          n, "telemetry", "max_mb", cfg->telemetry.max_mb,
          [](long long v) { return v >= 0 && v <= 1048576; },
          "a size in MiB, 0..1048576 (0: no limit)");
      r.integer(
          n, "telemetry", "keep", cfg->telemetry.keep,
          [](long long v) { return v >= 1 && v <= 100; }, "a number of files, 1..100");
    }
    if (const YAML::Node n = root["blackbox"];
        n.IsDefined() && r.section(n, "blackbox", {"seconds", "dir"})) {
      r.number(
          n, "blackbox", "seconds", cfg->blackbox.seconds,
          [](double v) { return v >= 0.0 && v <= 60.0; }, "a duration in [0, 60] s (0: off)");
      r.string(n, "blackbox", "dir", cfg->blackbox.dir);
    }
    if (const YAML::Node n = root["socket"];
        n.IsDefined() && r.section(n, "socket", {"path", "mode", "group"})) {
      r.string(n, "socket", "path", cfg->socket.path);
      if (const YAML::Node m = n["mode"]; m.IsDefined()) {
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
          cfg->socket.mode = static_cast<unsigned>(v);
        else
          r.error(m.Mark(), "socket.mode",
                  "expected an octal file mode like \"0660\", got " + render(m));
      }
      r.string(n, "socket", "group", cfg->socket.group);
      if (cfg->socket.path.empty() || cfg->socket.path.size() >= 108 ||
          cfg->socket.path.find('\0') != std::string::npos) {
        r.error(n.Mark(), "socket.path",
                "expected a socket path of 1..107 characters without NUL bytes");
      }
    }
    if (result.errors.empty()) validate_whole(r, root, *cfg);
  } catch (const YAML::Exception& e) {
    r.error(e.mark, "(document)", std::string("unreadable: ") + e.what());
  }
  if (result.errors.empty()) result.config = std::move(cfg);
  return result;
}

std::vector<std::string> check_on_this_host(const Config& c) {
  std::vector<std::string> errors;
  if (!c.socket.group.empty()) {
    group entry{};
    group* g = nullptr;
    std::vector<char> buf(16384);
    const int lookup = getgrnam_r(c.socket.group.c_str(), &entry, buf.data(), buf.size(), &g);
    if (g == nullptr) {
      errors.push_back(printable(
          c.source_path + ": socket.group: no such group on this host: " + c.socket.group +
          (lookup != 0 ? std::string(" (") + std::strerror(lookup) + ")" : std::string()) +
          " (the armctl package creates 'armctl')"));
    }
  }
  return errors;
}

ConfigResult load_config(const std::string& path) {
  // A configuration is a few kilobytes. A huge file (a wrong path, a log, an attack through
  // `armctl reload FILE`) would stall the supervisor while it parses and, under mlockall,
  // leave its memory locked for good; a FIFO or a device would block or never end: only a
  // regular file of at most kMaxConfigBytes is read (config/input_file.h).
  std::string error;
  const std::optional<std::string> text =
      read_input_file(path, kMaxConfigBytes, "config file", error);
  if (!text) {
    ConfigResult r;
    r.errors.push_back(error);
    return r;
  }
  return parse_config(*text, path);
}

}  // namespace armctl
