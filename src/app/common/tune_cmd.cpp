#include "app/common/tune_cmd.h"

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "app/common/cli.h"
#include "app/common/json.h"
#include "config/input_file.h"
#include "runtime/control_core.h"
#include "runtime/metrics.h"

namespace armctl {

namespace {

constexpr double kSaturationTol_V = 1e-9;
constexpr std::size_t kMaxPoints = 1000000;

// Shortest text that reads back as the same double (so a fragment reproduces the run exactly).
std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string pair_text(const Vec2& v) { return "[" + num(v(0)) + ", " + num(v(1)) + "]"; }

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t p = s.find(sep, start);
    out.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) return out;
    start = p + 1;
  }
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

bool parse_double(const std::string& text, double& v) {
  const std::string t = trim(text);
  if (t.empty()) return false;
  const char* first = t.data();
  if (*first == '+') ++first;
  const auto r = std::from_chars(first, t.data() + t.size(), v);
  return r.ec == std::errc() && r.ptr == t.data() + t.size() && std::isfinite(v);
}

const char* section_name(ControllerKind k) {
  return k == ControllerKind::kSyntheticVelocity ? "synthetic_velocity" : "inverse_dynamics";
}

std::vector<std::string> gain_keys(ControllerKind k) {
  if (k == ControllerKind::kSyntheticVelocity) return {"Kp", "Ki", "A", "Ko"};
  return {"Kp", "Kv"};
}

Vec2* gain_ref(ControllerConfig& c, const std::string& section, const std::string& key) {
  if (section == "synthetic_velocity") {
    auto& g = c.synthetic_velocity;
    if (key == "Kp") return &g.kp;
    if (key == "Ki") return &g.ki;
    if (key == "A") return &g.a;
    if (key == "Ko") return &g.ko;
  } else if (section == "inverse_dynamics") {
    auto& g = c.inverse_dynamics;
    if (key == "Kp") return &g.kp;
    if (key == "Kv") return &g.kv;
  }
  return nullptr;
}

std::string plant_label(double scale) {
  if (scale == 1.0) return "nominal plant";
  char buf[48];
  std::snprintf(buf, sizeof buf, "plant theta x %g", scale);
  return buf;
}

// A fragment or a config to merge into: a regular file of configuration size, never a FIFO
// or a device (config/input_file.h).
std::string read_file(const std::string& path, const char* flag) {
  std::string error;
  std::optional<std::string> text = read_input_file(path, kMaxConfigBytes, "file", error);
  if (!text) throw UsageError(std::string(flag) + ": " + error);
  return std::move(*text);
}

void write_file(const std::string& path, const std::string& text, const char* flag) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  f.close();
  if (!f) throw UsageError(std::string(flag) + ": cannot write '" + path + "'");
}

// ---- the line-preserving merge ---------------------------------------------------------------

int indent_of(const std::string& l) {
  int n = 0;
  while (static_cast<std::size_t>(n) < l.size() && l[static_cast<std::size_t>(n)] == ' ') ++n;
  return n;
}

bool blank_or_comment(const std::string& l) {
  const auto p = l.find_first_not_of(" \t\r");
  return p == std::string::npos || l[p] == '#';
}

// "  key: rest" -> key, rest; false if the line is not a plain block-mapping key.
bool split_key(const std::string& l, std::string& key, std::string& rest) {
  std::size_t i = static_cast<std::size_t>(indent_of(l));
  const std::size_t start = i;
  while (i < l.size() &&
         (std::isalnum(static_cast<unsigned char>(l[i])) || l[i] == '_' || l[i] == '-')) {
    ++i;
  }
  if (i == start || l[start] == '-') return false;
  key = l.substr(start, i - start);
  while (i < l.size() && l[i] == ' ') ++i;
  if (i >= l.size() || l[i] != ':') return false;
  if (i + 1 < l.size() && l[i + 1] != ' ' && l[i + 1] != '\r') return false;
  rest = l.substr(i + 1);
  return true;
}

// Where a trailing comment starts in a value text (npos if none): a '#' after a space, outside
// quotes.
std::size_t comment_start(const std::string& rest) {
  char quote = 0;
  for (std::size_t i = 0; i < rest.size(); ++i) {
    const char c = rest[i];
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#' && (i == 0 || rest[i - 1] == ' ' || rest[i - 1] == '\t')) {
      return i;
    }
  }
  return std::string::npos;
}

std::string merge_lines(const std::string& text, const std::vector<GainEntry>& gains) {
  std::vector<std::string> lines = split(text, '\n');
  const bool trailing_newline = !text.empty() && text.back() == '\n';
  if (trailing_newline) lines.pop_back();
  std::vector<bool> done(gains.size(), false);
  struct Header {
    std::ptrdiff_t line = -1;
    int indent = 0, child_indent = -1;
  };
  Header controller;
  std::map<std::string, Header> sections;
  std::vector<std::pair<int, std::string>> stack;
  std::vector<std::string> out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    std::string key, rest;
    if (blank_or_comment(l) || !split_key(l, key, rest)) {
      out.push_back(l);
      continue;
    }
    const int ind = indent_of(l);
    while (!stack.empty() && stack.back().first >= ind) stack.pop_back();
    const std::string parent = stack.empty() ? "" : [&] {
      std::string p;
      for (const auto& s : stack) p += (p.empty() ? "" : ".") + s.second;
      return p;
    }();
    stack.emplace_back(ind, key);
    if (parent == "controller" && controller.child_indent < 0) controller.child_indent = ind;
    if (parent.rfind("controller.", 0) == 0 && stack.size() == 3) {
      Header& h = sections[parent.substr(11)];
      if (h.child_indent < 0) h.child_indent = ind;
    }
    if (stack.size() == 1 && key == "controller") {
      controller.line = static_cast<std::ptrdiff_t>(out.size());
      controller.indent = ind;
    }
    if (stack.size() == 2 && parent == "controller") {
      Header& h = sections[key];
      h.line = static_cast<std::ptrdiff_t>(out.size());
      h.indent = ind;
    }
    std::size_t which = gains.size();
    if (stack.size() == 3 && parent.rfind("controller.", 0) == 0) {
      for (std::size_t g = 0; g < gains.size(); ++g) {
        if (!done[g] && parent == "controller." + gains[g].section && key == gains[g].key)
          which = g;
      }
    }
    if (which == gains.size()) {
      out.push_back(l);
      continue;
    }
    done[which] = true;
    const std::size_t cpos = comment_start(rest);
    std::string line = std::string(static_cast<std::size_t>(ind), ' ') + key + ": " +
                       pair_text(gains[which].value);
    if (cpos != std::string::npos) {
      const std::size_t column = l.size() - rest.size() + cpos;
      line += line.size() < column ? std::string(column - line.size(), ' ') : std::string(" ");
      line += rest.substr(cpos);
    }
    out.push_back(line);
    // A block value (nothing after the colon) continues on the following lines: drop them.
    if (trim(cpos == std::string::npos ? rest : rest.substr(0, cpos)).empty()) {
      while (i + 1 < lines.size()) {
        const std::string& n = lines[i + 1];
        const int ni = indent_of(n);
        const bool item =
            n.find_first_not_of(' ') != std::string::npos && n[static_cast<std::size_t>(ni)] == '-';
        if (blank_or_comment(n) || !(ni > ind || (ni == ind && item))) break;
        ++i;
      }
    }
  }
  // Gains the file does not have yet: insert them under their section (or a new one).
  std::vector<std::pair<std::ptrdiff_t, std::string>> inserts;  // after line, text
  std::map<std::string, std::vector<std::size_t>> missing;
  for (std::size_t g = 0; g < gains.size(); ++g) {
    if (!done[g]) missing[gains[g].section].push_back(g);
  }
  for (const auto& [section, list] : missing) {
    const auto it = sections.find(section);
    if (it != sections.end() && it->second.line >= 0) {
      const Header& h = it->second;
      const int ci = h.child_indent >= 0 ? h.child_indent : h.indent + 2;
      std::string block;
      for (const std::size_t g : list) {
        block += (block.empty() ? "" : "\n") + std::string(static_cast<std::size_t>(ci), ' ') +
                 gains[g].key + ": " + pair_text(gains[g].value);
      }
      inserts.emplace_back(h.line, block);
    } else {
      const int si = controller.line >= 0 ? (controller.child_indent >= 0 ? controller.child_indent
                                                                          : controller.indent + 2)
                                          : 2;
      const int step = controller.line >= 0 ? si - controller.indent : 2;
      std::string block = std::string(static_cast<std::size_t>(si), ' ') + section + ":";
      for (const std::size_t g : list) {
        block += "\n" + std::string(static_cast<std::size_t>(si + step), ' ') + gains[g].key +
                 ": " + pair_text(gains[g].value);
      }
      if (controller.line >= 0) {
        inserts.emplace_back(controller.line, block);
      } else {
        inserts.emplace_back(static_cast<std::ptrdiff_t>(out.size()) - 1, "controller:\n" + block);
      }
    }
  }
  std::sort(inserts.begin(), inserts.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [after, block] : inserts) {
    out.insert(out.begin() + (after + 1), block);
  }
  std::string result;
  for (std::size_t i = 0; i < out.size(); ++i) {
    result += out[i];
    if (i + 1 < out.size() || trailing_newline) result += "\n";
  }
  return result;
}

// Fallback for layouts the line merge does not follow (flow mappings, anchors): a YAML round
// trip, which loses comments.
std::string merge_yaml(const std::string& text, const std::vector<GainEntry>& gains) {
  YAML::Node root = YAML::Load(text);
  for (const GainEntry& g : gains) {
    YAML::Node seq(YAML::NodeType::Sequence);
    seq.push_back(g.value(0));
    seq.push_back(g.value(1));
    seq.SetStyle(YAML::EmitterStyle::Flow);
    root["controller"][g.section][g.key] = seq;
  }
  YAML::Emitter em;
  em.SetDoublePrecision(17);
  em << root;
  return std::string(em.c_str()) + "\n";
}

// "" if text parses and carries exactly the gains; else what is wrong.
std::string verify_merge(const std::string& text, const std::vector<GainEntry>& gains,
                         const std::string& name) {
  const ConfigResult r = parse_config(text, name);
  if (!r.config) {
    std::string all;
    for (const auto& e : r.errors) all += (all.empty() ? "" : "; ") + e;
    return all;
  }
  ControllerConfig c = r.config->controller;
  for (const GainEntry& g : gains) {
    const Vec2* v = gain_ref(c, g.section, g.key);
    if (!v || *v != g.value) return "controller." + g.section + "." + g.key + " did not take";
  }
  return "";
}

// ---- progress --------------------------------------------------------------------------------

class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}
  void operator()(std::size_t done, std::size_t total) {
    if (quiet_ || total == 0) return;
    const double t = elapsed();
    if (tty_) {
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(kWidth * done / total);
      const double eta =
          done ? t * static_cast<double>(total - done) / static_cast<double>(done) : 0.0;
      std::fprintf(stderr, "\rtune [%s%s] %zu/%zu runs  %.1f s  eta %.1f s ",
                   std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(kWidth - filled), '-').c_str(), done, total,
                   t, eta);
      if (done == total) std::fputc('\n', stderr);
      std::fflush(stderr);
    } else {
      const std::size_t decile = 10 * done / total;
      if (decile > last_decile_ || (done == total && !finished_)) {
        last_decile_ = decile;
        finished_ = done == total;
        std::fprintf(stderr, "tune: %zu/%zu runs (%zu %%), %.1f s\n", done, total,
                     100 * done / total, t);
      }
    }
  }
  [[nodiscard]] double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

 private:
  bool quiet_, tty_;
  std::size_t last_decile_ = 0;
  bool finished_ = false;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

std::string gains_json(const GainSpace& space, const Config& base, const std::vector<double>& p) {
  ControllerConfig c = base.controller;
  apply_gains(space, p, c);
  JsonObject o;
  for (const std::string& k : gain_keys(space.controller)) {
    const Vec2* v = gain_ref(c, section_name(space.controller), k);
    o.add_pair(k, (*v)(0), (*v)(1));
  }
  return o.str();
}

}  // namespace

// ---- the search space ------------------------------------------------------------------------

GainSpace parse_gain_space(const std::string& spec, ControllerKind controller, bool lhs,
                           double period_s) {
  GainSpace space;
  space.controller = controller;
  const std::vector<std::string> keys = gain_keys(controller);
  std::string valid;
  for (const auto& k : keys) {
    if (!valid.empty()) valid += ", ";
    valid += k;
    valid += " (or " + k;
    valid += "1/" + k;
    valid += "2)";
  }
  std::set<std::pair<std::string, int>> seen;
  for (const std::string& raw : split(spec, ',')) {
    const std::string item = trim(raw);
    if (item.empty()) throw UsageError("--grid: empty item in '" + spec + "'");
    const auto eq = item.find('=');
    if (eq == std::string::npos) {
      throw UsageError("--grid: '" + item + "': expected NAME=lo:hi" + (lhs ? "" : ":step") +
                       " or NAME=a|b|c");
    }
    GainAxis axis;
    axis.name = trim(item.substr(0, eq));
    const std::string values = trim(item.substr(eq + 1));
    for (const std::string& k : keys) {
      if (axis.name == k) axis.key = k, axis.joint = -1;
      if (axis.name == k + "1") axis.key = k, axis.joint = 0;
      if (axis.name == k + "2") axis.key = k, axis.joint = 1;
    }
    if (axis.key.empty()) {
      throw UsageError("--grid: '" + axis.name + "' is not a gain of " + to_string(controller) +
                       "; expected " + valid);
    }
    for (const int j : {0, 1}) {
      if ((axis.joint == -1 || axis.joint == j) && !seen.insert({axis.key, j}).second) {
        throw UsageError("--grid: '" + axis.name + "': joint " + std::to_string(j + 1) + " of " +
                         axis.key + " is set twice");
      }
    }
    const auto bad = [&](const std::string& what) {
      std::string msg = "--grid: '" + item;
      msg += "': ";
      msg += what;
      return UsageError(msg);
    };
    const std::vector<std::string> colon = split(values, ':');
    const std::vector<std::string> bar = split(values, '|');
    if (colon.size() > 1 && bar.size() > 1) throw bad("mixes ':' ranges and '|' lists");
    std::vector<double> nums;
    for (const std::string& t : colon.size() > 1 ? colon : bar) {
      double v = 0.0;
      if (!parse_double(t, v)) throw bad("'" + t + "' is not a number");
      nums.push_back(v);
    }
    if (lhs) {
      if (colon.size() == 2) {
        axis.lo = nums[0], axis.hi = nums[1];
        if (!(axis.hi >= axis.lo)) throw bad("expected lo <= hi");
      } else if (colon.size() == 1 && bar.size() == 1) {
        axis.lo = axis.hi = nums[0];
      } else {
        throw bad("with --samples, give a range lo:hi (or one value)");
      }
      nums = {axis.lo, axis.hi};
    } else if (colon.size() == 3) {
      const double lo = nums[0], hi = nums[1], step = nums[2];
      if (!(step > 0.0)) throw bad("the step must be positive");
      if (!(hi >= lo)) throw bad("expected lo <= hi");
      const double n = std::floor((hi - lo) / step + 1e-9) + 1.0;
      if (n > static_cast<double>(kMaxPoints)) throw bad("too many values");
      for (long k = 0; k < static_cast<long>(n); ++k) {
        axis.values.push_back(lo + static_cast<double>(k) * step);
      }
      nums = axis.values;
    } else if (colon.size() == 2) {
      throw bad("expected lo:hi:step (a range without a step needs --samples)");
    } else if (colon.size() > 3) {
      throw bad("expected lo:hi:step");
    } else {
      axis.values = nums;
    }
    for (const double v : nums) {
      if (!(v > 0.0)) throw bad("gains must be positive");
      if (axis.key == "A" && !(v * period_s < 2.0)) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "A must satisfy 0 < A T < 2, i.e. A < %g 1/s",
                      2.0 / period_s);
        throw bad(buf);
      }
    }
    space.axes.push_back(axis);
  }
  if (space.axes.empty()) throw UsageError("--grid: expected at least one NAME=values item");
  return space;
}

std::vector<std::vector<double>> grid_points(const GainSpace& space) {
  double total = 1.0;
  for (const GainAxis& a : space.axes) total *= static_cast<double>(a.values.size());
  if (total > static_cast<double>(kMaxPoints)) {
    throw UsageError("--grid: " + std::to_string(static_cast<long long>(total)) +
                     " gain sets; at most " + std::to_string(kMaxPoints) +
                     " (use --samples N for a Latin hypercube)");
  }
  std::vector<std::vector<double>> points;
  std::vector<std::size_t> idx(space.axes.size(), 0);
  while (true) {
    std::vector<double> p(space.axes.size());
    for (std::size_t d = 0; d < p.size(); ++d) p[d] = space.axes[d].values[idx[d]];
    points.push_back(std::move(p));
    // Odometer: the last axis changes fastest.
    std::size_t d = space.axes.size();
    while (d > 0) {
      --d;
      if (++idx[d] < space.axes[d].values.size()) break;
      idx[d] = 0;
      if (d == 0) return points;
    }
    if (space.axes.empty()) return points;
  }
}

std::vector<std::vector<double>> latin_hypercube(const GainSpace& space, int n,
                                                 std::uint64_t seed) {
  if (n < 1) throw UsageError("--samples: expected at least 1");
  std::mt19937_64 rng(seed);  // its output sequence is fixed by the standard
  const auto uniform = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  const auto count = static_cast<std::size_t>(n);
  std::vector<std::vector<double>> points(count, std::vector<double>(space.axes.size()));
  for (std::size_t d = 0; d < space.axes.size(); ++d) {
    std::vector<std::size_t> perm(count);
    for (std::size_t i = 0; i < count; ++i) perm[i] = i;
    for (std::size_t i = count - 1; i > 0; --i) std::swap(perm[i], perm[rng() % (i + 1)]);
    const GainAxis& a = space.axes[d];
    for (std::size_t i = 0; i < count; ++i) {
      const double u = (static_cast<double>(perm[i]) + uniform()) / static_cast<double>(count);
      // Four significant digits: readable in the table and the fragment, which then reproduces
      // the evaluated gains exactly.
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.4g", a.lo + u * (a.hi - a.lo));
      points[i][d] = std::clamp(std::strtod(buf, nullptr), a.lo, a.hi);
    }
  }
  return points;
}

void apply_gains(const GainSpace& space, const std::vector<double>& point, ControllerConfig& c) {
  for (std::size_t d = 0; d < space.axes.size(); ++d) {
    const GainAxis& a = space.axes[d];
    Vec2* v = gain_ref(c, section_name(space.controller), a.key);
    if (a.joint < 0) {
      (*v)(0) = (*v)(1) = point[d];
    } else {
      (*v)(a.joint) = point[d];
    }
  }
}

// ---- evaluation ------------------------------------------------------------------------------

Evaluation evaluate_offline(const Config& cfg, const SimulationOptions& opt) {
  // run_offline() itself, watching every tick: the whole-run peak |u| and the saturated ticks
  // (max_abs_u_V only counts after the settle time).
  Evaluation ev;
  ev.sim = run_offline(cfg, opt, [&](const TickRecord& rec) {
    for (std::size_t j = 0; j < 2; ++j) {
      const double u = std::abs(rec.u[j]);
      if (u > ev.peak_abs_u_V[j]) {
        ev.peak_abs_u_V[j] = u;
        ev.peak_t_s[j] = static_cast<double>(rec.tick) * cfg.loop.period_s;
      }
      if (u >= cfg.limits.u_max_V(static_cast<int>(j)) - kSaturationTol_V) ++ev.saturated_ticks[j];
    }
  });
  return ev;
}

std::vector<double> plant_scales(double mismatch) {
  if (mismatch > 0.0) return {1.0, 1.0 - mismatch, 1.0 + mismatch};
  return {1.0};
}

std::vector<Candidate> run_tune(const Config& base, const GainSpace& space,
                                const std::vector<std::vector<double>>& points,
                                const TuneOptions& opt,
                                const std::function<void(std::size_t, std::size_t)>& progress) {
  const std::vector<double> scales = plant_scales(opt.mismatch);
  const std::size_t units = points.size() * scales.size();
  std::vector<Evaluation> evals(units);
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex mu;
  std::condition_variable cv;
  std::exception_ptr error;
  const auto worker = [&] {
    while (true) {
      const std::size_t u = next.fetch_add(1, std::memory_order_relaxed);
      if (u >= units) return;
      try {
        Config cfg = base;
        apply_gains(space, points[u / scales.size()], cfg.controller);
        for (double& th : cfg.plant.theta) th *= scales[u % scales.size()];
        evals[u] = evaluate_offline(cfg, opt.sim);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
      }
      done.fetch_add(1, std::memory_order_release);
      cv.notify_one();
    }
  };
  const unsigned jobs = std::max(1u, std::min<unsigned>(opt.jobs, static_cast<unsigned>(units)));
  std::vector<std::thread> pool;
  pool.reserve(jobs);
  for (unsigned i = 0; i < jobs; ++i) pool.emplace_back(worker);
  {
    std::size_t reported = units + 1;  // nothing reported yet
    std::unique_lock<std::mutex> lock(mu);
    while (true) {
      const std::size_t d = done.load(std::memory_order_acquire);
      if (progress && d != reported) {
        lock.unlock();
        progress(d, units);
        reported = d;
        lock.lock();
      }
      if (d >= units) break;
      cv.wait_for(lock, std::chrono::milliseconds(100));
    }
  }
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);

  std::vector<Candidate> out(points.size());
  for (std::size_t p = 0; p < points.size(); ++p) {
    Candidate& c = out[p];
    c.index = p;
    c.point = points[p];
    c.worst_pp_m = -std::numeric_limits<double>::infinity();
    c.worst_rms_m = -std::numeric_limits<double>::infinity();
    for (std::size_t s = 0; s < scales.size(); ++s) {
      const Evaluation& e = evals[p * scales.size() + s];
      c.plants.push_back(e);
      const SimulationResult& r = e.sim;
      c.peak_abs_u_V = std::max({c.peak_abs_u_V, e.peak_abs_u_V[0], e.peak_abs_u_V[1]});
      if (s == 0) c.nominal_pp_m = r.contour_pp_m;
      if (c.rejected) continue;
      char buf[256];
      std::string saturation;
      for (int j = 0; j < 2 && saturation.empty(); ++j) {
        const auto ju = static_cast<std::size_t>(j);
        const double lim = base.limits.u_max_V(j);
        if (e.peak_abs_u_V[ju] >= lim - kSaturationTol_V) {
          std::snprintf(buf, sizeof buf,
                        "|u%d| reaches %.3f V >= limit %g V at t = %.3f s (%.3f s at the limit)",
                        j + 1, e.peak_abs_u_V[ju], lim, e.peak_t_s[ju],
                        static_cast<double>(e.saturated_ticks[ju]) * base.loop.period_s);
          saturation = buf;
        }
      }
      if (r.fault != FaultCode::kNone) {
        std::snprintf(buf, sizeof buf, "faults on the %s: %s at t = %.3f s",
                      plant_label(scales[s]).c_str(), to_string(r.fault), r.fault_t_s);
        c.rejected = true, c.reason = buf;
        if (!saturation.empty()) c.reason += "; it also saturates the D/A: " + saturation;
        continue;
      }
      if (!saturation.empty()) {
        c.rejected = true;
        c.reason = "saturates the D/A on the " + plant_label(scales[s]) + ": " + saturation;
        continue;
      }
      if (!std::isfinite(r.contour_pp_m)) {
        c.rejected = true;
        c.reason = "no Running samples after the settle time on the " + plant_label(scales[s]);
        continue;
      }
      c.worst_pp_m = std::max(c.worst_pp_m, r.contour_pp_m);
      c.worst_rms_m = std::max(c.worst_rms_m, r.contour_rms_m);
    }
    if (c.rejected) c.worst_pp_m = c.worst_rms_m = NAN;
  }
  return out;
}

std::vector<std::size_t> rank_candidates(const std::vector<Candidate>& c) {
  std::vector<std::size_t> order(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const Candidate &x = c[a], &y = c[b];
    if (x.rejected != y.rejected) return !x.rejected;
    if (x.rejected) return x.index < y.index;
    if (x.worst_pp_m != y.worst_pp_m) return x.worst_pp_m < y.worst_pp_m;
    return x.index < y.index;
  });
  return order;
}

// ---- fragments and merging -------------------------------------------------------------------

std::string gains_fragment(ControllerKind kind, const ControllerConfig& c,
                           const std::string& comment) {
  std::string s;
  for (const std::string& line : split(comment, '\n')) {
    if (!line.empty()) s += "# " + line + "\n";
  }
  s += "controller:\n  " + std::string(section_name(kind)) + ":\n";
  ControllerConfig copy = c;
  for (const std::string& k : gain_keys(kind)) {
    s += "    " + k + ": " + pair_text(*gain_ref(copy, section_name(kind), k)) + "\n";
  }
  return s;
}

std::vector<GainEntry> parse_fragment(const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw UsageError(name + ": not YAML: " + e.what());
  }
  const auto bad = [&](const std::string& what) { return UsageError(name + ": " + what); };
  if (!root.IsMap() || root.size() != 1 || !root["controller"] || !root["controller"].IsMap()) {
    throw bad("expected a fragment with one key, controller:, holding gains");
  }
  std::vector<GainEntry> out;
  for (const auto& sec : root["controller"]) {
    const std::string section = sec.first.as<std::string>();
    ControllerKind kind;
    if (section != "synthetic_velocity" && section != "inverse_dynamics") {
      throw bad("controller." + section +
                ": only the gain sections synthetic_velocity and inverse_dynamics belong in a "
                "gains fragment");
    }
    (void)parse_controller_kind(section.c_str(), kind);
    if (!sec.second.IsMap()) throw bad("controller." + section + ": expected a mapping of gains");
    const std::vector<std::string> keys = gain_keys(kind);
    for (const auto& g : sec.second) {
      const std::string key = g.first.as<std::string>();
      std::string path = "controller." + section;
      path += "." + key;
      if (std::find(keys.begin(), keys.end(), key) == keys.end())
        throw bad(path + ": unknown gain");
      const YAML::Node& v = g.second;
      if (!v.IsSequence() || v.size() != 2) throw bad(path + ": expected a list of 2 numbers");
      GainEntry e{section, key, Vec2::Zero()};
      for (std::size_t i = 0; i < 2; ++i) {
        double d = 0.0;
        if (!v[i].IsScalar() || !parse_double(v[i].Scalar(), d)) {
          throw bad(path + ": expected a list of 2 numbers");
        }
        e.value(static_cast<Eigen::Index>(i)) = d;
      }
      out.push_back(e);
    }
  }
  if (out.empty()) throw bad("no gains in the fragment");
  return out;
}

std::string merge_gains(const std::string& config_text, const std::vector<GainEntry>& gains,
                        const std::string& name) {
  std::string merged = merge_lines(config_text, gains);
  const std::string why = verify_merge(merged, gains, name);
  if (why.empty()) return merged;
  std::string fallback;
  try {
    fallback = merge_yaml(config_text, gains);
  } catch (const YAML::Exception&) {
  }
  if (!fallback.empty() && verify_merge(fallback, gains, name).empty()) return fallback;
  throw UsageError("--merge-into: the merged configuration is not valid: " + why);
}

// ---- the command -----------------------------------------------------------------------------

int tune_main(const std::vector<std::string>& argv) {
  const Args args(argv,
                  {"--config", "--controller", "--grid", "--samples", "--seed", "--jobs", "--top",
                   "--mismatch", "--out", "--merge-into", "--fragment", "--duration", "--settle"},
                  {"--json", "--quiet"});
  const auto merge_into = args.get("--merge-into");
  const auto out_path = args.get("--out");
  if (merge_into && !out_path) {
    throw UsageError(
        "--merge-into: also give --out NEW.yaml (the merged copy; FILE is not "
        "changed)");
  }
  if (const auto frag = args.get("--fragment")) {
    // Merge only: an earlier fragment into a configuration.
    if (!merge_into) throw UsageError("--fragment: expected --merge-into FILE --out NEW.yaml");
    if (args.has("--grid")) throw UsageError("--fragment: merges a fragment; leave out --grid");
    const auto gains = parse_fragment(read_file(*frag, "--fragment"), *frag);
    const std::string merged =
        merge_gains(read_file(*merge_into, "--merge-into"), gains, *out_path);
    write_file(*out_path, merged, "--out");
    std::printf("wrote %s: %s with the gains of %s\n", out_path->c_str(), merge_into->c_str(),
                frag->c_str());
    return 0;
  }

  const auto cfg_path = args.get("--config");
  if (!cfg_path) throw UsageError("--config: expected a configuration file (--config FILE)");
  const auto grid = args.get("--grid");
  if (!grid) throw UsageError("--grid: expected the gains to search, e.g. --grid \"Ko=4:16:4\"");
  const auto loaded = load_config_or_throw(*cfg_path);
  Config base = *loaded;
  if (const auto c = args.get("--controller")) {
    if (!parse_controller_kind(c->c_str(), base.controller.type)) {
      throw UsageError("--controller: expected synthetic-velocity or inverse-dynamics, got '" + *c +
                       "'");
    }
  }
  const ControllerKind kind = base.controller.type;
  const bool lhs = args.has("--samples");
  if (args.has("--seed") && !lhs) throw UsageError("--seed: only with --samples N");
  const GainSpace space = parse_gain_space(*grid, kind, lhs, base.loop.period_s);
  std::vector<std::vector<double>> points;
  std::uint64_t seed = 1;
  if (lhs) {
    const long long n = *args.integer("--samples", 1, static_cast<long long>(kMaxPoints));
    seed = static_cast<std::uint64_t>(args.integer("--seed", 0, (1LL << 62)).value_or(1));
    points = latin_hypercube(space, static_cast<int>(n), seed);
  } else {
    points = grid_points(space);
  }
  TuneOptions opt;
  opt.sim.duration_s = args.positive("--duration").value_or(10.0);
  opt.sim.settle_s = args.positive("--settle", true).value_or(2.0);
  if (opt.sim.settle_s >= opt.sim.duration_s) {
    throw UsageError("--settle: expected less than --duration");
  }
  if (const auto m = args.get("--mismatch")) {
    double v = -1.0;
    if (!parse_double(*m, v) || !(v >= 0.0 && v < 1.0)) {
      throw UsageError("--mismatch: expected a fraction in [0, 1), e.g. 0.1, got '" + *m + "'");
    }
    opt.mismatch = v;
  }
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  opt.jobs = static_cast<unsigned>(args.integer("--jobs", 1, 1024).value_or(hw));
  const auto top = static_cast<std::size_t>(args.integer("--top", 1, 1000000).value_or(10));
  const bool json = args.has("--json");

  Progress progress(args.has("--quiet"));
  const std::vector<Candidate> cands =
      run_tune(base, space, points, opt, [&](std::size_t d, std::size_t t) { progress(d, t); });
  const double wall = progress.elapsed();
  const std::vector<std::size_t> order = rank_candidates(cands);
  const std::vector<double> scales = plant_scales(opt.mismatch);
  const std::size_t accepted = static_cast<std::size_t>(
      std::count_if(cands.begin(), cands.end(), [](const Candidate& c) { return !c.rejected; }));
  const std::size_t runs = cands.size() * scales.size();

  std::string fragment;
  if (accepted > 0) {
    const Candidate& best = cands[order[0]];
    ControllerConfig c = base.controller;
    apply_gains(space, best.point, c);
    std::string scale_list;
    for (const double sc : scales) scale_list += (scale_list.empty() ? "" : ", ") + num(sc);
    char comment[512];
    std::snprintf(comment, sizeof comment,
                  "armctl tune: best of %zu gain sets (%zu accepted) for %s on %s\n"
                  "worst-case contour p-p %.6g m over %zu plant(s) (theta x {%s}), %g s runs, "
                  "settle %g s",
                  cands.size(), accepted, to_string(kind), cfg_path->c_str(), best.worst_pp_m,
                  scales.size(), scale_list.c_str(), opt.sim.duration_s, opt.sim.settle_s);
    fragment = gains_fragment(kind, c, comment);
  }

  if (json) {
    JsonObject o;
    o.add("config", *cfg_path)
        .add("controller", to_string(kind))
        .add("mode", lhs ? "latin-hypercube" : "grid")
        .add("sets", static_cast<unsigned long long>(cands.size()))
        .add("runs", static_cast<unsigned long long>(runs))
        .add("accepted", static_cast<unsigned long long>(accepted))
        .add("jobs", opt.jobs)
        .add("wall_s", wall)
        .add("duration_s", opt.sim.duration_s)
        .add("settle_s", opt.sim.settle_s)
        .add("mismatch", opt.mismatch);
    if (lhs) o.add("seed", static_cast<unsigned long long>(seed));
    std::string ranking = "[", rejected = "[";
    std::size_t rank = 0, shown_rejected = 0;
    for (const std::size_t i : order) {
      const Candidate& c = cands[i];
      if (!c.rejected) {
        if (rank >= top) continue;
        JsonObject r;
        r.add("rank", static_cast<unsigned long long>(++rank))
            .add("index", static_cast<unsigned long long>(c.index))
            .raw("gains", gains_json(space, base, c.point))
            .add("worst_pp_m", c.worst_pp_m)
            .add("nominal_pp_m", c.nominal_pp_m)
            .add("worst_rms_m", c.worst_rms_m)
            .add("peak_abs_u_V", c.peak_abs_u_V);
        ranking += (rank > 1 ? "," : "") + r.str();
      } else {
        JsonObject r;
        r.add("index", static_cast<unsigned long long>(c.index))
            .raw("gains", gains_json(space, base, c.point))
            .add("reason", c.reason)
            .add("peak_abs_u_V", c.peak_abs_u_V);
        rejected += (shown_rejected++ ? "," : "") + r.str();
      }
    }
    o.raw("ranking", ranking + "]").raw("rejected", rejected + "]");
    if (!fragment.empty()) o.add("fragment", fragment);
    std::cout << o.str() << "\n";
  } else {
    std::printf(
        "%s, %s: %zu gain sets x %zu plant(s) = %zu runs of %g s on %u thread(s) in "
        "%.2f s\n",
        cfg_path->c_str(), to_string(kind), cands.size(), scales.size(), runs, opt.sim.duration_s,
        opt.jobs, wall);
    std::printf(
        "accepted %zu, rejected %zu (saturate the D/A at limits.u_max_V = [%g, %g] V or "
        "fault)\n\n",
        accepted, cands.size() - accepted, base.limits.u_max_V(0), base.limits.u_max_V(1));
    std::printf("%4s %6s", "rank", "set");
    for (const GainAxis& a : space.axes) std::printf(" %9s", a.name.c_str());
    std::printf(" %14s %14s %14s %10s\n", "worst p-p [m]", "nominal p-p", "worst rms [m]",
                "max|u| [V]");
    std::size_t rank = 0;
    for (const std::size_t i : order) {
      const Candidate& c = cands[i];
      if (c.rejected || rank >= top) break;
      std::printf("%4zu %6zu", ++rank, c.index);
      for (const double v : c.point) std::printf(" %9.4g", v);
      std::printf(" %14.6f %14.6f %14.6f %10.3f\n", c.worst_pp_m, c.nominal_pp_m, c.worst_rms_m,
                  c.peak_abs_u_V);
    }
    if (accepted < cands.size()) {
      std::printf("\nrejected (first %zu):\n", std::min(top, cands.size() - accepted));
      std::size_t shown = 0;
      for (const std::size_t i : order) {
        const Candidate& c = cands[i];
        if (!c.rejected || shown >= top) continue;
        ++shown;
        std::printf("  set %zu (", c.index);
        for (std::size_t d = 0; d < c.point.size(); ++d) {
          std::printf("%s%s=%g", d ? " " : "", space.axes[d].name.c_str(), c.point[d]);
        }
        std::printf("): %s\n", c.reason.c_str());
      }
    }
  }
  if (accepted == 0) {
    std::fprintf(stderr, "armctl tune: every gain set was rejected; no fragment written\n");
    return 1;
  }
  if (merge_into) {
    const auto gains = parse_fragment(fragment, "the best gains");
    const std::string target = read_file(*merge_into, "--merge-into");
    const std::string merged = merge_gains(target, gains, *out_path);
    write_file(*out_path, merged, "--out");
    if (!json)
      std::printf("\nwrote %s: %s with the best gains\n", out_path->c_str(), merge_into->c_str());
    const ConfigResult mc = parse_config(merged, *out_path);
    if (mc.config && mc.config->controller.type != kind && !json) {
      std::printf("note: %s runs controller.type %s; the merged gains are for %s\n",
                  out_path->c_str(), to_string(mc.config->controller.type), to_string(kind));
    }
  } else if (out_path) {
    write_file(*out_path, fragment, "--out");
    if (!json) std::printf("\nwrote %s\n", out_path->c_str());
  }
  if (!json && !merge_into) std::printf("\n%s", fragment.c_str());
  return 0;
}

}  // namespace armctl
