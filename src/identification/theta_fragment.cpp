#include "identification/theta_fragment.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "base/numbers.h"
#include "base/text.h"
#include "config/config.h"
#include "config/yaml_merge.h"
#include "model/physical_theta.h"

namespace armctl {

// The file's helpers in a namespace of their own: the room builds as one unity translation unit,
// where another file's anonymous-namespace helper of the same name would collide with these.
namespace theta_yaml {
using namespace yaml_merge;  // the comment-keeping merge (src/config/yaml_merge.h)
namespace {

constexpr std::size_t kThetaCount = std::tuple_size_v<ThetaVector>;
// The repository's line length: a theta list longer than this is written on two lines, theta_1..6
// (inertia) and theta_7..12 (friction), as config/sim.yaml does.
constexpr std::size_t kMaxColumns = 100;

// ---- text ------------------------------------------------------------------------------------

// Six significant digits: the fragment is read by people; the fit's standard errors are far
// larger than the rounding.
std::string fragment_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// "a, b, c" of theta[first, last) in the given format.
std::string joined_numbers(const ThetaVector& v, std::size_t first, std::size_t last,
                           std::string (*format)(double)) {
  std::string s;
  for (std::size_t i = first; i < last; ++i) s += (i == first ? "" : ", ") + format(v[i]);
  return s;
}

std::string flow_list(const ThetaVector& v, std::string (*format)(double)) {
  return "[" + joined_numbers(v, 0, kThetaCount, format) + "]";
}

// A run's file name or a warning as a YAML scalar: plain if it is an ordinary path (run.csv,
// runs/a.csv), else double-quoted with escapes, so that any text reads back as itself.
std::string yaml_string(const std::string& s) {
  const auto path_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '/' ||
           c == '-';
  };
  const bool plain =
      !s.empty() && std::all_of(s.begin(), s.end(), path_char) &&
      (std::isalnum(static_cast<unsigned char>(s[0])) || s[0] == '_' || s[0] == '/') &&
      s.find_first_of("./") != std::string::npos;
  if (plain) return s;
  std::string q = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      q += '\\';
      q += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned>(c));
      q += buf;
    } else {
      q += c;
    }
  }
  return q + "\"";
}

std::string string_list(const std::vector<std::string>& items) {
  std::string s;
  for (const std::string& item : items) s += (s.empty() ? "" : ", ") + yaml_string(item);
  return "[" + s + "]";
}

// ---- reading a fragment ----------------------------------------------------------------------

// Reads one fragment, every error naming the file and the key.
class FragmentReader {
 public:
  explicit FragmentReader(const std::string& name) : name_(name) {}

  [[nodiscard]] IdentifyError error(const std::string& key, const std::string& what) const {
    return IdentifyError(name_ + ": " + key + ": " + what);
  }

  // Only the fragment's own keys: a full configuration or a typo is refused, not half-read.
  void only_keys(const YAML::Node& map, const std::string& path,
                 const std::set<std::string>& allowed) const {
    for (const auto& kv : map) {
      const std::string key = kv.first.Scalar();
      if (allowed.count(key) == 0) {
        std::string dotted = path;
        if (!dotted.empty()) dotted += '.';
        dotted += key;
        throw error(dotted, "not a key of a theta fragment");
      }
    }
  }

  // node[key] as a mapping; an undefined node if absent.
  [[nodiscard]] YAML::Node section(const YAML::Node& root, const std::string& key) const {
    const YAML::Node n = root[key];
    if (n.IsDefined() && !n.IsMap()) throw error(key, "expected a mapping, got " + kind(n));
    return n;
  }

  // 12 plain finite numbers, each > 0 (positive) or >= 0.
  [[nodiscard]] ThetaVector twelve(const YAML::Node& parent, const std::string& path,
                                   bool positive) const {
    const std::string key = path.substr(path.rfind('.') + 1);
    const char* what = positive ? "positive" : "non-negative";
    if (!parent.IsDefined() || !parent[key].IsDefined()) {
      throw error(path, std::string("missing (expected a list of 12 ") + what + " numbers)");
    }
    const YAML::Node n = parent[key];
    if (!n.IsSequence() || n.size() != kThetaCount) {
      throw error(path, std::string("expected a list of 12 ") + what + " numbers, got " +
                            (n.IsSequence() ? std::to_string(n.size()) + " items" : kind(n)));
    }
    ThetaVector v{};
    for (std::size_t i = 0; i < kThetaCount; ++i) {
      if (!plain_number(n[i], v[i]) || v[i] < 0.0 || (positive && v[i] == 0.0)) {
        throw error(path, "theta_" + std::to_string(i + 1) + " is '" + text(n[i]) +
                              "': expected a " + what + " finite number");
      }
    }
    return v;
  }

  void identification(const YAML::Node& id, IdentifiedTheta& out) const;

  // identification.<key>: absent, or two non-negative finite numbers (one per joint) [V].
  void residual_pair(const YAML::Node& id, const char* key, std::array<double, 2>& out) const {
    const YAML::Node n = id[key];
    if (!n.IsDefined()) return;
    const std::string path = std::string("identification.") + key;
    if (!n.IsSequence() || n.size() != 2) {
      throw error(path,
                  "expected a list of 2 non-negative numbers (one per joint), got " + text(n));
    }
    for (std::size_t j = 0; j < 2; ++j) {
      if (!plain_number(n[j], out[j]) || out[j] < 0.0) {
        throw error(path, "joint " + std::to_string(j + 1) + "'s is '" + text(n[j]) +
                              "': expected a non-negative finite number");
      }
    }
  }

  [[nodiscard]] static std::string kind(const YAML::Node& n) {
    if (n.IsMap()) return "a mapping";
    if (n.IsSequence()) return "a list";
    if (n.IsNull()) return "nothing";
    return "'" + n.Scalar() + "'";
  }

 private:
  // A plain (unquoted) decimal: no hex, no .inf or .nan (a theta must be a finite number).
  static bool plain_number(const YAML::Node& n, double& v) {
    if (!n.IsScalar() || n.Tag() != "?") return false;
    return parse_number(n.Scalar(), v);
  }
  static std::string text(const YAML::Node& n) { return n.IsScalar() ? n.Scalar() : kind(n); }

  std::vector<std::string> strings(const YAML::Node& n, const std::string& path) const {
    if (!n.IsSequence()) throw error(path, "expected a list of strings, got " + kind(n));
    std::vector<std::string> out;
    for (const auto& item : n) {
      if (!item.IsScalar()) throw error(path, "expected a list of strings, got " + kind(item));
      out.push_back(item.Scalar());
    }
    return out;
  }

  std::string name_;
};

// identification: the standard errors (required) and what the fit reports about itself.
void FragmentReader::identification(const YAML::Node& id, IdentifiedTheta& out) const {
  out.std_error = twelve(id, "identification.theta_std_error", false);
  only_keys(id, "identification",
            {"theta_std_error", "condition_number", "rows", "runs", "consistent", "warnings",
             "residual_rms_V", "residual_floor_V", "residual_to_floor"});
  residual_pair(id, "residual_rms_V", out.residual_rms_V);
  residual_pair(id, "residual_floor_V", out.residual_floor_V);
  if (const YAML::Node n = id["condition_number"]; n.IsDefined()) {
    if (!plain_number(n, out.condition_number) || out.condition_number < 0.0) {
      throw error("identification.condition_number",
                  "expected a finite number >= 0, got " + text(n));
    }
  }
  if (const YAML::Node n = id["rows"]; n.IsDefined()) {
    const std::string s = n.IsScalar() ? n.Scalar() : "";
    if (n.Tag() != "?" || (!s.empty() && s[0] == '+') || !parse_number(s, out.rows)) {
      throw error("identification.rows", "expected a count of rows, got " + text(n));
    }
  }
  if (const YAML::Node n = id["runs"]; n.IsDefined()) out.runs = strings(n, "identification.runs");
  if (const YAML::Node n = id["consistent"]; n.IsDefined()) {
    if (!n.IsScalar() || n.Tag() != "?" || !YAML::convert<bool>::decode(n, out.consistent)) {
      throw error("identification.consistent", "expected true or false, got " + text(n));
    }
  }
  if (const YAML::Node n = id["warnings"]; n.IsDefined()) {
    out.warnings = strings(n, "identification.warnings");
  }
}

// ---- the line merge: writing theta -------------------------------------------------------------

// "  theta: [..]" on one line, or on two (theta_1..6, then theta_7..12 at cont_indent).
std::vector<std::string> theta_flow_lines(int ind, const ThetaVector& theta, bool two_lines,
                                          int cont_indent) {
  const std::string head = spaces(ind) + "theta: [";
  if (!two_lines) return {head + joined_numbers(theta, 0, kThetaCount, shortest_text) + "]"};
  const int cont = cont_indent > ind ? cont_indent : static_cast<int>(head.size());
  return {head + joined_numbers(theta, 0, 6, shortest_text) + ",",
          spaces(cont) + joined_numbers(theta, 6, kThetaCount, shortest_text) + "]"};
}

// One line if it fits within kMaxColumns, else two.
std::vector<std::string> theta_lines_fitting(int ind, const ThetaVector& theta) {
  std::vector<std::string> one = theta_flow_lines(ind, theta, false, 0);
  if (one[0].size() <= kMaxColumns) return one;
  return theta_flow_lines(ind, theta, true, 0);
}

// theta: [a, b, ... (possibly over several lines) ...]  # comment: the same number of lines (one
// or two), the first line's and the closing line's comments kept at their columns, any other
// comment inside the list kept as a comment line before it.
std::optional<Replacement> replace_flow(const std::vector<std::string>& lines, std::size_t i,
                                        int ind, std::size_t open_column,
                                        const ThetaVector& theta) {
  const std::optional<FlowSpan> span = flow_span(lines, i, open_column);
  if (!span) return std::nullopt;
  Replacement r;
  r.last = span->last;
  const bool two_lines = span->last > i;
  const int cont_indent = two_lines ? indent_of(lines[i + 1]) : 0;
  std::vector<std::string> out = theta_flow_lines(ind, theta, two_lines, cont_indent);
  std::string first_comment, last_comment;
  std::size_t first_column = 0, last_column = 0;
  for (const FlowComment& fc : span->comments) {
    if (fc.line == i) {
      first_comment = fc.text, first_column = fc.column;
    } else if (fc.line == span->last) {
      last_comment = fc.text, last_column = fc.column;
    } else {
      r.lines.push_back(spaces(ind) + fc.text);
    }
  }
  const std::string& closing = lines[span->last];
  if (const std::size_t c = comment_start(closing, span->after); c != std::string::npos) {
    last_comment += (last_comment.empty() ? "" : " ") + closing.substr(c);
    if (last_column == 0) last_column = c;
  }
  if (!two_lines) {
    if (first_comment.empty()) first_comment = last_comment, first_column = last_column;
    last_comment.clear();
  }
  out.front() = with_comment(out.front(), first_comment, first_column);
  out.back() = with_comment(out.back(), last_comment, last_column);
  r.lines.insert(r.lines.end(), out.begin(), out.end());
  return r;
}

// theta: followed by "- item" lines: a block list again, item k's comment kept on item k;
// comment lines among the items stay where they were.
Replacement replace_block_list(const std::vector<std::string>& lines, std::size_t i,
                               std::size_t last, const ThetaVector& theta) {
  Replacement r;
  r.last = last;
  r.lines.push_back(lines[i]);  // "theta:" and its own comment
  int item_indent = -1;
  std::size_t k = 0;
  for (std::size_t j = i + 1; j <= last; ++j) {
    const std::string& l = lines[j];
    const int li = indent_of(l);
    const std::size_t c = comment_start(l);
    const std::string comment = c == std::string::npos ? "" : l.substr(c);
    const bool item = !blank_or_comment(l) && l[static_cast<std::size_t>(li)] == '-';
    if (item && item_indent < 0) item_indent = li;
    if (blank_or_comment(l)) {
      r.lines.push_back(l);
    } else if (item && li == item_indent && k < kThetaCount) {
      r.lines.push_back(with_comment(spaces(li) + "- " + shortest_text(theta[k++]), comment, c));
    } else if (!comment.empty()) {
      r.lines.push_back(spaces(item_indent) + comment);  // an item beyond the 12th, or its tail
    }
  }
  for (; k < kThetaCount; ++k)
    r.lines.push_back(spaces(item_indent) + "- " + shortest_text(theta[k]));
  return r;
}

// The key at line i (indent ind, after the colon: rest) and its value replaced by theta.
std::optional<Replacement> replace_theta(const std::vector<std::string>& lines, std::size_t i,
                                         int ind, const std::string& rest,
                                         const ThetaVector& theta) {
  const std::string& l = lines[i];
  const std::size_t rest_column = l.size() - rest.size();
  const std::size_t c = comment_start(rest);
  const std::string value(trim(std::string_view(rest).substr(0, c)));
  const std::string comment = c == std::string::npos ? "" : rest.substr(c);
  if (value.rfind('[', 0) == 0) {
    return replace_flow(lines, i, ind, l.find('[', rest_column), theta);
  }
  Replacement r;
  r.last = i;
  if (value.empty()) {
    r.last = end_of_block(lines, i, ind);
    for (std::size_t j = i + 1; j <= r.last; ++j) {
      if (!blank_or_comment(lines[j])) {
        if (lines[j][static_cast<std::size_t>(indent_of(lines[j]))] == '-') {
          return replace_block_list(lines, i, r.last, theta);
        }
        break;
      }
    }
  } else if (value[0] == '|' || value[0] == '>') {
    r.last = end_of_block_scalar(lines, i, ind);
  } else if (value[0] == '{') {
    return std::nullopt;  // a mapping where the list belongs: the configuration check says so
  }
  for (std::size_t j = i + 1; j <= r.last; ++j) {
    if (blank_or_comment(lines[j]) && !trim(lines[j]).empty()) r.lines.push_back(lines[j]);
  }
  r.lines.push_back(with_comment(theta_flow_lines(ind, theta, false, 0)[0], comment,
                                 rest_column + (c == std::string::npos ? 0 : c)));
  return r;
}

// The text with model.theta (and plant.theta) replaced, or inserted where a section lacks it
// (the first child of its header, at the children's indent; a section the file lacks: appended
// at the end); every other line as it was.
std::string merge_lines(const std::string& text, const ThetaVector& theta, bool plant) {
  std::vector<std::string> sections = {"model"};
  if (plant) sections.emplace_back("plant");
  std::set<std::string> merged;
  LineMerge merge(text);
  merge.walk(
      [&](const std::vector<std::string>& lines, const KeyLine& k) -> std::optional<Replacement> {
        const bool wanted = std::find(sections.begin(), sections.end(), k.parent) != sections.end();
        if (k.depth != 1 || k.key != "theta" || !wanted || merged.count(k.parent) > 0) {
          return std::nullopt;
        }
        std::optional<Replacement> r = replace_theta(lines, k.index, k.indent, k.rest, theta);
        if (r) merged.insert(k.parent);
        return r;
      });
  const int step = merge.indent_step() > 0 ? merge.indent_step() : 2;
  std::vector<std::string> appended;
  for (const std::string& name : sections) {
    if (merged.count(name) > 0) continue;
    if (const Header* h = merge.header(name)) {
      const int child = h->child_indent >= 0 ? h->child_indent : h->indent + step;
      merge.insert_after(h->line, theta_lines_fitting(child, theta));
    } else {
      appended.push_back(name + ":");
      for (const std::string& l : theta_lines_fitting(step, theta)) appended.push_back(l);
    }
  }
  merge.append(std::move(appended));
  return merge.text();
}

}  // namespace
}  // namespace theta_yaml

std::string theta_fragment(const IdentifiedTheta& id, const std::string& comment) {
  std::string s;
  for (const std::string& line : split(comment, '\n')) {
    if (!line.empty()) s += "# " + line + "\n";
  }
  const std::string theta = theta_yaml::flow_list(id.theta, theta_yaml::fragment_number);
  s += "model:\n  theta: " + theta + "  # Table 1 units, 6 digits\n";
  if (id.for_plant) s += "plant:\n  theta: " + theta + "\n";
  s += "identification:  # not configuration: the merge leaves it behind\n";
  s += "  theta_std_error: " + theta_yaml::flow_list(id.std_error, theta_yaml::fragment_number) +
       "  # one standard error per theta, same units\n";
  s += "  condition_number: " + theta_yaml::fragment_number(id.condition_number) +
       "  # of the column-normalised regressor\n";
  s += "  rows: " + std::to_string(id.rows) + "  # regressor rows per joint the fit used\n";
  s += "  runs: " + theta_yaml::string_list(id.runs) + "\n";
  s += std::string("  consistent: ") + (id.consistent ? "true" : "false") +
       "  # the physical-consistency checks passed\n";
  s += "  warnings: " + theta_yaml::string_list(id.warnings) +
       "  # what the checks flagged (may be empty)\n";
  if (id.residual_floor_V[0] > 0.0 && id.residual_floor_V[1] > 0.0) {
    const auto pair = [](double a, double b) {
      return "[" + theta_yaml::fragment_number(a) + ", " + theta_yaml::fragment_number(b) + "]";
    };
    s += "  residual_rms_V: " + pair(id.residual_rms_V[0], id.residual_rms_V[1]) +
         "  # per joint, of F u - phi theta\n";
    s += "  residual_floor_V: " + pair(id.residual_floor_V[0], id.residual_floor_V[1]) +
         "  # what the encoders' resolution explains\n";
    s += "  residual_to_floor: " +
         pair(id.residual_rms_V[0] / id.residual_floor_V[0],
              id.residual_rms_V[1] / id.residual_floor_V[1]) +
         "\n";
  }
  return s;
}

IdentifiedTheta parse_theta_fragment(const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw IdentifyError(name + ": not YAML: " + e.what());
  }
  if (!root.IsMap()) {
    throw IdentifyError(name +
                        ": expected a theta fragment (a mapping with model.theta and "
                        "identification.theta_std_error), got " +
                        theta_yaml::FragmentReader::kind(root));
  }
  const theta_yaml::FragmentReader reader(name);
  reader.only_keys(root, "", {"model", "plant", "identification"});
  IdentifiedTheta id;
  const YAML::Node model = reader.section(root, "model");
  id.theta = reader.twelve(model, "model.theta", true);
  reader.only_keys(model, "model", {"theta"});
  if (const YAML::Node plant = reader.section(root, "plant"); plant.IsDefined()) {
    const ThetaVector plant_theta = reader.twelve(plant, "plant.theta", true);
    reader.only_keys(plant, "plant", {"theta"});
    if (plant_theta != id.theta) {
      throw reader.error("plant.theta",
                         "differs from model.theta (a fragment holds one identified theta)");
    }
    id.for_plant = true;
  }
  reader.identification(reader.section(root, "identification"), id);
  // identification.consistent is the writer's claim, not a check: the checks are made again
  // here, and a theta that is no arm (the plant would blow up, inverse dynamics fault) refused.
  const std::vector<std::string> problems = physical_theta_problems(id.theta);
  if (!problems.empty()) {
    std::string all;
    for (const std::string& p : problems) all += (all.empty() ? "" : "; ") + p;
    if (id.consistent) all += " (identification.consistent: true says otherwise)";
    throw reader.error("model.theta", "not a physical arm: " + all);
  }
  return id;
}

std::string merge_theta(const std::string& config_text, const ThetaVector& theta, bool plant,
                        const std::string& name) {
  std::vector<yaml_merge::TreeList> lists = {{{"model", "theta"}, {theta.begin(), theta.end()}}};
  if (plant) lists.push_back({{"plant", "theta"}, {theta.begin(), theta.end()}});
  const auto carries = [&](const Config& c) -> std::string {
    if (c.model.theta != theta) return "model.theta did not take";
    if (plant && c.plant.theta != theta) return "plant.theta did not take";
    return "";
  };
  std::string why;
  if (auto merged = yaml_merge::checked_merge(
          config_text, theta_yaml::merge_lines(config_text, theta, plant), lists,
          yaml_merge::TreeNumbers::kShortest, name, carries, why)) {
    return *std::move(merged);
  }
  throw IdentifyError(name + ": the merged configuration is not valid: " + why);
}

}  // namespace armctl
