#include "tuning/gains_yaml.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>

#include "config/yaml_lines.h"
#include "tuning/errors.h"
#include "tuning/gain_space.h"
#include "tuning/text.h"

namespace armctl {

using namespace tuning_text;  // the room's own text helpers (src/tuning/text.h)
using namespace yaml_lines;   // the line reader the merges share (src/config/yaml_lines.h)

namespace {

// ---- the line-preserving merge ---------------------------------------------------------------

// Where a mapping key is in the merged output: its line (-1 if absent), its indent and its
// children's (-1 until one is seen).
struct Header {
  std::ptrdiff_t line = -1;
  int indent = 0, child_indent = -1;
};

// What the walk over the file has found of controller: and its sections.
struct Layout {
  Header controller;
  std::map<std::string, Header> sections;
};

// The keys enclosing the current line, outermost first, with their indents.
using KeyStack = std::vector<std::pair<int, std::string>>;

// "controller.synthetic_velocity": the dotted path of the stack.
std::string dotted_path(const KeyStack& stack) {
  std::string p;
  for (const auto& s : stack) p += (p.empty() ? "" : ".") + s.second;
  return p;
}

// Records the key just pushed (at output line out_line) if it is controller:, one of its
// sections, or the first child of either (which gives the indent of inserted keys).
void note_header(Layout& layout, const KeyStack& stack, const std::string& parent,
                 const std::string& key, int ind, std::size_t out_line) {
  if (parent == "controller" && layout.controller.child_indent < 0) {
    layout.controller.child_indent = ind;
  }
  if (parent.rfind("controller.", 0) == 0 && stack.size() == 3) {
    Header& h = layout.sections[parent.substr(11)];
    if (h.child_indent < 0) h.child_indent = ind;
  }
  if (stack.size() == 1 && key == "controller") {
    layout.controller.line = static_cast<std::ptrdiff_t>(out_line);
    layout.controller.indent = ind;
  }
  if (stack.size() == 2 && parent == "controller") {
    Header& h = layout.sections[key];
    h.line = static_cast<std::ptrdiff_t>(out_line);
    h.indent = ind;
  }
}

// The gain not yet merged that this key is (controller.<section>.<key>), gains.size() if none.
std::size_t gain_of_key(const std::vector<GainEntry>& gains, const std::vector<bool>& done,
                        const KeyStack& stack, const std::string& parent, const std::string& key) {
  std::size_t which = gains.size();
  if (stack.size() == 3 && parent.rfind("controller.", 0) == 0) {
    for (std::size_t g = 0; g < gains.size(); ++g) {
      if (!done[g] && parent == "controller." + gains[g].section && key == gains[g].key) which = g;
    }
  }
  return which;
}

// "  key: [a, b]", the line's trailing comment kept at its column (or one space after).
std::string replaced_line(const std::string& l, const std::string& rest, std::size_t cpos, int ind,
                          const std::string& key, const Vec2& value) {
  std::string line =
      std::string(static_cast<std::size_t>(ind), ' ') + key + ": " + pair_text(value);
  if (cpos != std::string::npos) {
    const std::size_t column = l.size() - rest.size() + cpos;
    line += line.size() < column ? std::string(column - line.size(), ' ') : std::string(" ");
    line += rest.substr(cpos);
  }
  return line;
}

// The last line of a block value that starts after line i (indented deeper, or a list at the
// key's indent); i if the value was on the key's line.
std::size_t end_of_block_value(const std::vector<std::string>& lines, std::size_t i, int ind,
                               const std::string& value_text) {
  if (!trim(value_text).empty()) return i;
  while (i + 1 < lines.size()) {
    const std::string& n = lines[i + 1];
    const int ni = indent_of(n);
    const bool item =
        n.find_first_not_of(' ') != std::string::npos && n[static_cast<std::size_t>(ni)] == '-';
    if (blank_or_comment(n) || !(ni > ind || (ni == ind && item))) break;
    ++i;
  }
  return i;
}

// After output line, the text to insert there.
using Inserts = std::vector<std::pair<std::ptrdiff_t, std::string>>;

// The keys of list under their existing section header h.
std::string block_under_section(const Header& h, const std::vector<GainEntry>& gains,
                                const std::vector<std::size_t>& list) {
  const int ci = h.child_indent >= 0 ? h.child_indent : h.indent + 2;
  std::string block;
  for (const std::size_t g : list) {
    block += (block.empty() ? "" : "\n") + std::string(static_cast<std::size_t>(ci), ' ') +
             gains[g].key + ": " + pair_text(gains[g].value);
  }
  return block;
}

// A new section with the keys of list, under controller: (or a new controller: at the end).
void insert_new_section(const Layout& layout, std::size_t out_size, const std::string& section,
                        const std::vector<GainEntry>& gains, const std::vector<std::size_t>& list,
                        Inserts& inserts) {
  const Header& controller = layout.controller;
  const int si = controller.line >= 0 ? (controller.child_indent >= 0 ? controller.child_indent
                                                                      : controller.indent + 2)
                                      : 2;
  const int step = controller.line >= 0 ? si - controller.indent : 2;
  std::string block = std::string(static_cast<std::size_t>(si), ' ') + section + ":";
  for (const std::size_t g : list) {
    block += "\n" + std::string(static_cast<std::size_t>(si + step), ' ') + gains[g].key + ": " +
             pair_text(gains[g].value);
  }
  if (controller.line >= 0) {
    inserts.emplace_back(controller.line, block);
  } else {
    inserts.emplace_back(static_cast<std::ptrdiff_t>(out_size) - 1, "controller:\n" + block);
  }
}

// Gains the file does not have yet: under their section (or a new one), inserted into out.
void insert_missing_gains(const Layout& layout, const std::vector<GainEntry>& gains,
                          const std::vector<bool>& done, std::vector<std::string>& out) {
  Inserts inserts;
  std::map<std::string, std::vector<std::size_t>> missing;
  for (std::size_t g = 0; g < gains.size(); ++g) {
    if (!done[g]) missing[gains[g].section].push_back(g);
  }
  for (const auto& [section, list] : missing) {
    const auto it = layout.sections.find(section);
    if (it != layout.sections.end() && it->second.line >= 0) {
      inserts.emplace_back(it->second.line, block_under_section(it->second, gains, list));
    } else {
      insert_new_section(layout, out.size(), section, gains, list, inserts);
    }
  }
  // From the bottom up, so that each insert's line number still holds.
  std::sort(inserts.begin(), inserts.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [after, block] : inserts) {
    out.insert(out.begin() + (after + 1), block);
  }
}

std::string join_lines(const std::vector<std::string>& out, bool trailing_newline) {
  std::string result;
  for (std::size_t i = 0; i < out.size(); ++i) {
    result += out[i];
    if (i + 1 < out.size() || trailing_newline) result += "\n";
  }
  return result;
}

std::string merge_lines(const std::string& text, const std::vector<GainEntry>& gains) {
  std::vector<std::string> lines = split(text, '\n');
  const bool trailing_newline = !text.empty() && text.back() == '\n';
  if (trailing_newline) lines.pop_back();
  std::vector<bool> done(gains.size(), false);
  Layout layout;
  KeyStack stack;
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
    const std::string parent = dotted_path(stack);
    stack.emplace_back(ind, key);
    note_header(layout, stack, parent, key, ind, out.size());
    const std::size_t which = gain_of_key(gains, done, stack, parent, key);
    if (which == gains.size()) {
      out.push_back(l);
      continue;
    }
    done[which] = true;
    const std::size_t cpos = comment_start(rest);
    out.push_back(replaced_line(l, rest, cpos, ind, key, gains[which].value));
    // A block value (nothing after the colon) continues on the following lines: drop them.
    i = end_of_block_value(lines, i, ind, cpos == std::string::npos ? rest : rest.substr(0, cpos));
  }
  insert_missing_gains(layout, gains, done, out);
  return join_lines(out, trailing_newline);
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

}  // namespace

std::string gains_fragment(ControllerKind kind, const ControllerConfig& c,
                           const std::string& comment) {
  std::string s;
  for (const std::string& line : split(comment, '\n')) {
    if (!line.empty()) s += "# " + line + "\n";
  }
  s += "controller:\n  " + std::string(gain_section_name(kind)) + ":\n";
  ControllerConfig copy = c;
  for (const std::string& k : gain_keys(kind)) {
    s += "    " + k + ": " + pair_text(*gain_ref(copy, gain_section_name(kind), k)) + "\n";
  }
  return s;
}

std::vector<GainEntry> parse_fragment(const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw TuneError(name + ": not YAML: " + e.what());
  }
  const auto bad = [&](const std::string& what) { return TuneError(name + ": " + what); };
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
  throw TuneError("--merge-into: the merged configuration is not valid: " + why);
}

// ---- the command -----------------------------------------------------------------------------

}  // namespace armctl
