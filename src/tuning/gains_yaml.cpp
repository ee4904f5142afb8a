#include "tuning/gains_yaml.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <map>
#include <optional>
#include <string>

#include "base/text.h"
#include "config/schema.h"
#include "config/yaml_merge.h"
#include "tuning/errors.h"
#include "tuning/gain_space.h"
#include "tuning/text.h"

namespace armctl {

using tuning_text::pair_text;
using tuning_text::parse_double;

namespace {

using yaml_merge::LineMerge;

// The gain not yet merged that this key is (controller.<section>.<key>), gains.size() if none.
std::size_t gain_of_key(const std::vector<GainEntry>& gains, const std::vector<bool>& done,
                        const yaml_merge::KeyLine& k) {
  std::size_t which = gains.size();
  if (k.depth == 2 && k.parent.rfind("controller.", 0) == 0) {
    for (std::size_t g = 0; g < gains.size(); ++g) {
      if (!done[g] && k.parent == "controller." + gains[g].section && k.key == gains[g].key) {
        which = g;
      }
    }
  }
  return which;
}

// The last line of a block value that starts after line i (indented deeper, or a list at the
// key's indent, up to the first blank or comment line); i if the value was on the key's line.
std::size_t end_of_gain_value(const std::vector<std::string>& lines, std::size_t i, int ind,
                              const std::string& value_text) {
  if (!trim(value_text).empty()) return i;
  while (i + 1 < lines.size()) {
    const std::string& n = lines[i + 1];
    const int ni = yaml_merge::indent_of(n);
    const bool item =
        n.find_first_not_of(' ') != std::string::npos && n[static_cast<std::size_t>(ni)] == '-';
    if (yaml_merge::blank_or_comment(n) || !(ni > ind || (ni == ind && item))) break;
    ++i;
  }
  return i;
}

// "  key: [a, b]" in place of the gain's line and value, its trailing comment kept at its column.
yaml_merge::Replacement replaced_gain(const std::vector<std::string>& lines,
                                      const yaml_merge::KeyLine& k, const Vec2& value) {
  const std::string& l = lines[k.index];
  const std::size_t cpos = yaml_merge::comment_start(k.rest);
  const std::string line = yaml_merge::spaces(k.indent) + k.key + ": " + pair_text(value);
  yaml_merge::Replacement r;
  if (cpos == std::string::npos) {
    r.lines.push_back(line);
  } else {
    r.lines.push_back(
        yaml_merge::with_comment(line, k.rest.substr(cpos), l.size() - k.rest.size() + cpos));
  }
  // A block value (nothing after the colon) continues on the following lines: they go too.
  r.last = end_of_gain_value(lines, k.index, k.indent,
                             cpos == std::string::npos ? k.rest : k.rest.substr(0, cpos));
  return r;
}

// "key: [a, b]" lines of list, at indent.
std::vector<std::string> gain_lines(int indent, const std::vector<GainEntry>& gains,
                                    const std::vector<std::size_t>& list) {
  std::vector<std::string> block;
  block.reserve(list.size());
  for (const std::size_t g : list) {
    block.push_back(yaml_merge::spaces(indent) + gains[g].key + ": " + pair_text(gains[g].value));
  }
  return block;
}

// Gains the file does not have yet: under their section, or in a new section under controller:
// (or a new controller: at the end).
void insert_missing_gains(LineMerge& merge, const std::vector<GainEntry>& gains,
                          const std::vector<bool>& done) {
  std::map<std::string, std::vector<std::size_t>> missing;
  for (std::size_t g = 0; g < gains.size(); ++g) {
    if (!done[g]) missing[gains[g].section].push_back(g);
  }
  const yaml_merge::Header* controller = merge.header("controller");
  for (const auto& [section, list] : missing) {
    if (const yaml_merge::Header* h = merge.header("controller." + section)) {
      const int ci = h->child_indent >= 0 ? h->child_indent : h->indent + 2;
      merge.insert_after(h->line, gain_lines(ci, gains, list));
      continue;
    }
    const int si = controller ? (controller->child_indent >= 0 ? controller->child_indent
                                                               : controller->indent + 2)
                              : 2;
    const int step = controller ? si - controller->indent : 2;
    std::vector<std::string> block = gain_lines(si + step, gains, list);
    block.insert(block.begin(), yaml_merge::spaces(si) + section + ":");
    if (controller) {
      merge.insert_after(controller->line, std::move(block));
    } else {
      block.insert(block.begin(), "controller:");
      merge.insert_after(static_cast<std::ptrdiff_t>(merge.output_size()) - 1, std::move(block));
    }
  }
}

std::string merge_lines(const std::string& text, const std::vector<GainEntry>& gains) {
  std::vector<bool> done(gains.size(), false);
  LineMerge merge(text);
  merge.walk([&](const std::vector<std::string>& lines,
                 const yaml_merge::KeyLine& k) -> std::optional<yaml_merge::Replacement> {
    const std::size_t which = gain_of_key(gains, done, k);
    if (which == gains.size()) return std::nullopt;
    done[which] = true;
    return replaced_gain(lines, k, gains[which].value);
  });
  insert_missing_gains(merge, gains, done);
  return merge.text();
}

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
    if (section != gain_section(ControllerKind::kSyntheticVelocity) &&
        section != gain_section(ControllerKind::kInverseDynamics)) {
      throw bad("controller." + section + ": only the gain sections " +
                gain_section(ControllerKind::kSyntheticVelocity) + " and " +
                gain_section(ControllerKind::kInverseDynamics) + " belong in a gains fragment");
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
  std::vector<yaml_merge::TreeList> lists;
  lists.reserve(gains.size());
  for (const GainEntry& g : gains) {
    lists.push_back({{"controller", g.section, g.key}, {g.value(0), g.value(1)}});
  }
  const auto carries = [&](const Config& config) -> std::string {
    ControllerConfig c = config.controller;
    for (const GainEntry& g : gains) {
      const Vec2* v = gain_ref(c, g.section, g.key);
      if (!v || *v != g.value) return "controller." + g.section + "." + g.key + " did not take";
    }
    return "";
  };
  std::string why;
  if (auto merged = yaml_merge::checked_merge(config_text, merge_lines(config_text, gains), lists,
                                              yaml_merge::TreeNumbers::kSeventeenDigits, name,
                                              carries, why)) {
    return *std::move(merged);
  }
  throw TuneError("--merge-into: the merged configuration is not valid: " + why);
}

}  // namespace armctl
