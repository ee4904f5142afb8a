#include "identification/theta_fragment.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "config/config.h"
#include "config/yaml_lines.h"
#include "model/physical_theta.h"

namespace armctl {

// The file's helpers in a namespace of their own: the room builds as one unity translation unit,
// where another file's anonymous-namespace trim() or indent_of() would collide with these.
namespace theta_yaml {
using namespace yaml_lines;  // the line reader the merges share (src/config/yaml_lines.h)
namespace {

constexpr std::size_t kThetaCount = std::tuple_size_v<ThetaVector>;
// The repository's line length: a theta list longer than this is written on two lines, theta_1..6
// (inertia) and theta_7..12 (friction), as config/sim.yaml does.
constexpr std::size_t kMaxColumns = 100;

// ---- text ------------------------------------------------------------------------------------

// Shortest text that reads back as the same double: the merged configuration must carry exactly
// the theta it was given.
std::string exact_number(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// Six significant digits: the fragment is read by people; the fit's standard errors are far
// larger than the rounding.
std::string fragment_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t p = s.find('\n', start);
    out.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) return out;
    start = p + 1;
  }
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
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
    const std::string& s = n.Scalar();
    const char* first = s.data() + (!s.empty() && s[0] == '+' ? 1 : 0);
    const auto r = std::from_chars(first, s.data() + s.size(), v, std::chars_format::general);
    return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v);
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
            {"theta_std_error", "condition_number", "rows", "runs", "consistent", "warnings"});
  if (const YAML::Node n = id["condition_number"]; n.IsDefined()) {
    if (!plain_number(n, out.condition_number) || out.condition_number < 0.0) {
      throw error("identification.condition_number",
                  "expected a finite number >= 0, got " + text(n));
    }
  }
  if (const YAML::Node n = id["rows"]; n.IsDefined()) {
    const std::string s = n.IsScalar() ? n.Scalar() : "";
    const auto r = std::from_chars(s.data(), s.data() + s.size(), out.rows);
    if (n.Tag() != "?" || s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size()) {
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

// ---- the line merge: layout --------------------------------------------------------------------

// A flow collection ([...] or {...}) that opens at lines[first][column], possibly over several
// lines: where it closes, and the comments met on the way.
struct FlowComment {
  std::size_t line = 0, column = 0;
  std::string text;  // from the '#'
};
struct FlowSpan {
  std::size_t last = 0;   // the line holding the closing bracket
  std::size_t after = 0;  // the column just after it
  std::vector<FlowComment> comments;
};

std::optional<FlowSpan> flow_span(const std::vector<std::string>& lines, std::size_t first,
                                  std::size_t column) {
  FlowSpan span;
  int depth = 0;
  for (std::size_t li = first; li < lines.size(); ++li) {
    const std::string& l = lines[li];
    char quote = 0;
    for (std::size_t i = li == first ? column : 0; i < l.size(); ++i) {
      const char c = l[i];
      if (quote) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '#' && (i == 0 || l[i - 1] == ' ' || l[i - 1] == '\t')) {
        span.comments.push_back({li, i, trim(l.substr(i))});
        break;
      } else if (c == '[' || c == '{') {
        ++depth;
      } else if ((c == ']' || c == '}') && --depth == 0) {
        span.last = li;
        span.after = i + 1;
        return span;
      }
    }
  }
  return std::nullopt;
}

// The lines after `key:` (at indent ind) that belong to its block value: deeper-indented lines,
// or "- item" lines at the key's indent; blank and comment lines only between them. Returns the
// last such line (i if none).
std::size_t end_of_block(const std::vector<std::string>& lines, std::size_t i, int ind) {
  std::size_t last = i;
  for (std::size_t j = i + 1; j < lines.size(); ++j) {
    const std::string& n = lines[j];
    if (blank_or_comment(n)) continue;
    const int ni = indent_of(n);
    const bool item = n[static_cast<std::size_t>(ni)] == '-';
    if (!(ni > ind || (ni == ind && item))) break;
    last = j;
  }
  return last;
}

// A block scalar (key: | or key: >): its lines are the blank or deeper-indented ones after it.
std::size_t end_of_block_scalar(const std::vector<std::string>& lines, std::size_t i, int ind) {
  std::size_t last = i;
  for (std::size_t j = i + 1; j < lines.size(); ++j) {
    if (trim(lines[j]).empty()) continue;
    if (indent_of(lines[j]) <= ind) break;
    last = j;
  }
  return last;
}

// ---- the line merge: writing theta -------------------------------------------------------------

std::string spaces(int n) { return std::string(static_cast<std::size_t>(std::max(n, 0)), ' '); }

// "  theta: [..]" on one line, or on two (theta_1..6, then theta_7..12 at cont_indent).
std::vector<std::string> theta_flow_lines(int ind, const ThetaVector& theta, bool two_lines,
                                          int cont_indent) {
  const std::string head = spaces(ind) + "theta: [";
  if (!two_lines) return {head + joined_numbers(theta, 0, kThetaCount, exact_number) + "]"};
  const int cont = cont_indent > ind ? cont_indent : static_cast<int>(head.size());
  return {head + joined_numbers(theta, 0, 6, exact_number) + ",",
          spaces(cont) + joined_numbers(theta, 6, kThetaCount, exact_number) + "]"};
}

// One line if it fits within kMaxColumns, else two.
std::vector<std::string> theta_lines_fitting(int ind, const ThetaVector& theta) {
  std::vector<std::string> one = theta_flow_lines(ind, theta, false, 0);
  if (one[0].size() <= kMaxColumns) return one;
  return theta_flow_lines(ind, theta, true, 0);
}

// line + comment, the comment at `column` if the line is shorter, else one space after it.
std::string with_comment(std::string line, const std::string& comment, std::size_t column) {
  if (comment.empty()) return line;
  line += line.size() < column ? std::string(column - line.size(), ' ') : std::string(" ");
  return line + comment;
}

// What replaces a theta key and its value in the output.
struct Replacement {
  std::size_t last = 0;  // the last input line it replaces
  std::vector<std::string> lines;
};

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
      r.lines.push_back(with_comment(spaces(li) + "- " + exact_number(theta[k++]), comment, c));
    } else if (!comment.empty()) {
      r.lines.push_back(spaces(item_indent) + comment);  // an item beyond the 12th, or its tail
    }
  }
  for (; k < kThetaCount; ++k)
    r.lines.push_back(spaces(item_indent) + "- " + exact_number(theta[k]));
  return r;
}

// The key at line i (indent ind, after the colon: rest) and its value replaced by theta.
std::optional<Replacement> replace_theta(const std::vector<std::string>& lines, std::size_t i,
                                         int ind, const std::string& rest,
                                         const ThetaVector& theta) {
  const std::string& l = lines[i];
  const std::size_t rest_column = l.size() - rest.size();
  const std::size_t c = comment_start(rest);
  const std::string value = trim(c == std::string::npos ? rest : rest.substr(0, c));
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

// ---- the line merge: the walk ------------------------------------------------------------------

// A section that must hold theta (model:, and plant: when asked): its header's line in the output
// (-1 if absent), its indent, its children's (-1 until one is seen), whether theta was replaced.
struct Section {
  std::string name;
  std::ptrdiff_t header = -1;
  int indent = 0, child_indent = -1;
  bool merged = false;
};

struct Walk {
  std::vector<Section> sections;
  int indent_step = -1;  // the file's own indentation (its first nested key), for new sections
};

Section* find_section(Walk& w, const std::string& name) {
  for (Section& s : w.sections) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

// Copies the lines a value of another key continues on (a flow list or mapping over several
// lines, a block scalar) so that the walk does not read them as keys; returns the last one.
std::size_t copy_value_lines(const std::vector<std::string>& lines, std::size_t i, int ind,
                             const std::string& rest, std::vector<std::string>& out) {
  const std::size_t c = comment_start(rest);
  const std::string value = trim(c == std::string::npos ? rest : rest.substr(0, c));
  std::size_t last = i;
  if (!value.empty() && (value[0] == '[' || value[0] == '{')) {
    const std::size_t open = lines[i].size() - rest.size() + rest.find(value[0]);
    if (const auto span = flow_span(lines, i, open)) last = span->last;
  } else if (!value.empty() && (value[0] == '|' || value[0] == '>')) {
    last = end_of_block_scalar(lines, i, ind);
  }
  for (std::size_t j = i + 1; j <= last; ++j) out.push_back(lines[j]);
  return last;
}

// theta where a section lacks it: the first child of its header, at the children's indent; a
// section the file lacks: appended at the end.
void insert_missing(const Walk& w, const ThetaVector& theta, std::vector<std::string>& out) {
  const int step = w.indent_step > 0 ? w.indent_step : 2;
  std::vector<std::pair<std::ptrdiff_t, std::vector<std::string>>> inserts;
  std::vector<std::string> appended;
  for (const Section& s : w.sections) {
    if (s.merged) continue;
    if (s.header >= 0) {
      const int child = s.child_indent >= 0 ? s.child_indent : s.indent + step;
      inserts.emplace_back(s.header, theta_lines_fitting(child, theta));
    } else {
      appended.push_back(s.name + ":");
      for (const std::string& l : theta_lines_fitting(step, theta)) appended.push_back(l);
    }
  }
  // From the bottom up, so that each header's line number still holds.
  std::sort(inserts.begin(), inserts.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [header, block] : inserts) {
    out.insert(out.begin() + (header + 1), block.begin(), block.end());
  }
  if (!appended.empty() && !out.empty() && !trim(out.back()).empty()) out.emplace_back();
  out.insert(out.end(), appended.begin(), appended.end());
}

std::string join_lines(const std::vector<std::string>& out, bool trailing_newline) {
  std::string result;
  for (std::size_t i = 0; i < out.size(); ++i) {
    result += out[i];
    if (i + 1 < out.size() || trailing_newline) result += "\n";
  }
  return result;
}

// The text with model.theta (and plant.theta) replaced or inserted, every other line as it was.
std::string merge_lines(const std::string& text, const ThetaVector& theta, bool plant) {
  std::vector<std::string> lines = split_lines(text);
  const bool trailing_newline = !text.empty() && text.back() == '\n';
  if (trailing_newline) lines.pop_back();
  Walk w;
  w.sections.push_back({"model"});
  if (plant) w.sections.push_back({"plant"});
  std::vector<std::pair<int, std::string>> stack;  // the keys enclosing the line, with indents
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
    Section* parent = stack.size() == 1 ? find_section(w, stack[0].second) : nullptr;
    if (stack.size() == 1 && w.indent_step < 0) w.indent_step = ind - stack[0].first;
    if (parent && parent->child_indent < 0) parent->child_indent = ind;
    Section* header = stack.empty() ? find_section(w, key) : nullptr;
    if (header && header->header < 0) {
      header->header = static_cast<std::ptrdiff_t>(out.size());
      header->indent = ind;
    }
    stack.emplace_back(ind, key);
    if (parent && key == "theta" && !parent->merged) {
      if (const auto r = replace_theta(lines, i, ind, rest, theta)) {
        parent->merged = true;
        out.insert(out.end(), r->lines.begin(), r->lines.end());
        i = r->last;
        continue;
      }
    }
    out.push_back(l);
    i = copy_value_lines(lines, i, ind, rest, out);
  }
  insert_missing(w, theta, out);
  return join_lines(out, trailing_newline);
}

// ---- the fallback and the check --------------------------------------------------------------

// For layouts the line merge does not follow (flow mappings, anchors): a YAML round trip, which
// loses the comments. "" if the text is not a YAML mapping.
std::string merge_yaml(const std::string& text, const ThetaVector& theta, bool plant) {
  YAML::Node root = YAML::Load(text);
  if (!root.IsMap()) return "";
  const auto list = [&] {
    YAML::Node seq(YAML::NodeType::Sequence);
    for (const double t : theta) seq.push_back(exact_number(t));  // written plain
    seq.SetStyle(YAML::EmitterStyle::Flow);
    return seq;
  };
  root["model"]["theta"] = list();
  if (plant) root["plant"]["theta"] = list();
  YAML::Emitter em;
  em << root;
  return std::string(em.c_str()) + "\n";
}

// "" if text is a valid configuration carrying exactly theta; else what is wrong.
std::string merge_problem(const std::string& text, const ThetaVector& theta, bool plant,
                          const std::string& name) {
  const ConfigResult r = parse_config(text, name);
  if (!r.config) {
    std::string all;
    for (const std::string& e : r.errors) all += (all.empty() ? "" : "; ") + e;
    return all;
  }
  if (r.config->model.theta != theta) return "model.theta did not take";
  if (plant && r.config->plant.theta != theta) return "plant.theta did not take";
  return "";
}

}  // namespace
}  // namespace theta_yaml

std::string theta_fragment(const IdentifiedTheta& id, const std::string& comment) {
  std::string s;
  for (const std::string& line : theta_yaml::split_lines(comment)) {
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
       "  # what they flagged (may be empty)\n";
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
  std::string merged = theta_yaml::merge_lines(config_text, theta, plant);
  const std::string why = theta_yaml::merge_problem(merged, theta, plant, name);
  if (why.empty()) return merged;
  std::string fallback;
  try {
    fallback = theta_yaml::merge_yaml(config_text, theta, plant);
  } catch (const YAML::Exception&) {
  }
  if (!fallback.empty() && theta_yaml::merge_problem(fallback, theta, plant, name).empty())
    return fallback;
  throw IdentifyError(name + ": the merged configuration is not valid: " + why);
}

}  // namespace armctl
