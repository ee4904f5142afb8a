#include "config/yaml_merge.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>

#include "base/numbers.h"
#include "base/text.h"

namespace armctl::yaml_merge {

int indent_of(const std::string& l) {
  const auto p = l.find_first_not_of(' ');
  return static_cast<int>(p == std::string::npos ? l.size() : p);
}

bool blank_or_comment(const std::string& l) {
  const auto p = l.find_first_not_of(kBlanks);
  return p == std::string::npos || l[p] == '#';
}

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

namespace {

// The first column from `from` on, outside quotes, where a comment starts (a '#' at the start or
// after a blank) or that `stop` accepts; npos if none.
template <typename Stop>
std::size_t scan_unquoted(const std::string& s, std::size_t from, Stop stop) {
  char quote = 0;
  for (std::size_t i = from; i < s.size(); ++i) {
    const char c = s[i];
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if ((c == '#' && (i == 0 || s[i - 1] == ' ' || s[i - 1] == '\t')) || stop(c)) {
      return i;
    }
  }
  return std::string::npos;
}

}  // namespace

std::size_t comment_start(const std::string& s, std::size_t from) {
  return scan_unquoted(s, from, [](char) { return false; });
}

std::string spaces(int n) { return std::string(static_cast<std::size_t>(std::max(n, 0)), ' '); }

std::string with_comment(std::string line, const std::string& comment, std::size_t column) {
  if (comment.empty()) return line;
  line += line.size() < column ? std::string(column - line.size(), ' ') : std::string(" ");
  return line + comment;
}

std::optional<FlowSpan> flow_span(const std::vector<std::string>& lines, std::size_t first,
                                  std::size_t column) {
  FlowSpan span;
  int depth = 0;
  const auto bracket = [](char c) { return c == '[' || c == '{' || c == ']' || c == '}'; };
  for (std::size_t li = first; li < lines.size(); ++li) {
    const std::string& l = lines[li];
    for (std::size_t i = scan_unquoted(l, li == first ? column : 0, bracket);
         i != std::string::npos; i = scan_unquoted(l, i + 1, bracket)) {
      const char c = l[i];
      if (c == '#') {
        span.comments.push_back({li, i, std::string(trim(std::string_view(l).substr(i)))});
        break;
      }
      if (c == '[' || c == '{') {
        ++depth;
      } else if (--depth == 0) {
        span.last = li;
        span.after = i + 1;
        return span;
      }
    }
  }
  return std::nullopt;
}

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

std::size_t end_of_block_scalar(const std::vector<std::string>& lines, std::size_t i, int ind) {
  std::size_t last = i;
  for (std::size_t j = i + 1; j < lines.size(); ++j) {
    if (trim(lines[j]).empty()) continue;
    if (indent_of(lines[j]) <= ind) break;
    last = j;
  }
  return last;
}

namespace {

// The last line a key's value continues on (a flow collection over several lines, a block
// scalar): i if the value is on the key's line or is a block of keys the walk reads itself.
std::size_t end_of_value(const std::vector<std::string>& lines, std::size_t i, int ind,
                         const std::string& rest) {
  const std::size_t c = comment_start(rest);
  const std::string_view value = trim(std::string_view(rest).substr(0, c));
  if (!value.empty() && (value[0] == '[' || value[0] == '{')) {
    const std::size_t open = lines[i].size() - rest.size() + rest.find(value[0]);
    if (const auto span = flow_span(lines, i, open)) return span->last;
  } else if (!value.empty() && (value[0] == '|' || value[0] == '>')) {
    return end_of_block_scalar(lines, i, ind);
  }
  return i;
}

}  // namespace

LineMerge::LineMerge(const std::string& text) {
  std::vector<std::string> pieces = split(text, '\n');
  trailing_newline_ = !text.empty() && text.back() == '\n';
  if (trailing_newline_) pieces.pop_back();
  lines_ = std::move(pieces);
}

void LineMerge::walk(const Edit& edit) {
  std::vector<std::pair<int, std::string>> stack;  // the keys enclosing the line, with indents
  for (std::size_t i = 0; i < lines_.size(); ++i) {
    const std::string& l = lines_[i];
    KeyLine k;
    if (blank_or_comment(l) || !split_key(l, k.key, k.rest)) {
      out_.push_back(l);
      continue;
    }
    k.index = i;
    k.indent = indent_of(l);
    while (!stack.empty() && stack.back().first >= k.indent) stack.pop_back();
    for (const auto& s : stack) k.parent += (k.parent.empty() ? "" : ".") + s.second;
    k.depth = stack.size();
    if (k.depth == 1 && indent_step_ < 0) indent_step_ = k.indent - stack[0].first;
    if (k.depth > 0) {
      Header& parent = headers_[k.parent];
      if (parent.child_indent < 0) parent.child_indent = k.indent;
    }
    Header& own = headers_[k.parent.empty() ? k.key : k.parent + "." + k.key];
    if (own.line < 0) {
      own.line = static_cast<std::ptrdiff_t>(out_.size());
      own.indent = k.indent;
    }
    stack.emplace_back(k.indent, k.key);
    if (std::optional<Replacement> r = edit(lines_, k)) {
      out_.insert(out_.end(), r->lines.begin(), r->lines.end());
      i = r->last;
      continue;
    }
    out_.push_back(l);
    const std::size_t last = end_of_value(lines_, i, k.indent, k.rest);
    for (++i; i <= last; ++i) out_.push_back(lines_[i]);
    i = last;
  }
}

const Header* LineMerge::header(const std::string& path) const {
  const auto it = headers_.find(path);
  return it == headers_.end() ? nullptr : &it->second;
}

void LineMerge::insert_after(std::ptrdiff_t after, std::vector<std::string> block) {
  inserts_.emplace_back(after, std::move(block));
}

void LineMerge::append(std::vector<std::string> block) {
  appended_.insert(appended_.end(), block.begin(), block.end());
}

std::string LineMerge::text() const {
  std::vector<std::string> out = out_;
  auto inserts = inserts_;
  // From the bottom up, so that each insert's line number still holds.
  std::stable_sort(inserts.begin(), inserts.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [after, block] : inserts) {
    out.insert(out.begin() + (after + 1), block.begin(), block.end());
  }
  if (!appended_.empty() && !out.empty() && !trim(out.back()).empty()) out.emplace_back();
  out.insert(out.end(), appended_.begin(), appended_.end());
  std::string result;
  for (std::size_t i = 0; i < out.size(); ++i) {
    result += out[i];
    if (i + 1 < out.size() || trailing_newline_) result += "\n";
  }
  return result;
}

std::string merge_problem(const std::string& text, const std::string& name,
                          const Carries& carries) {
  const ConfigResult r = parse_config(text, name);
  if (!r.config) {
    std::string all;
    for (const std::string& e : r.errors) all += (all.empty() ? "" : "; ") + e;
    return all;
  }
  return carries(*r.config);
}

namespace {

// config_text with the lists set, through yaml-cpp (the comments are lost); "" if the text is
// neither a mapping nor empty.
std::string round_trip(const std::string& config_text, const std::vector<TreeList>& lists,
                       TreeNumbers numbers) {
  YAML::Node root = YAML::Load(config_text);
  if (!root.IsMap() && !root.IsNull()) return "";
  for (const TreeList& list : lists) {
    YAML::Node seq(YAML::NodeType::Sequence);
    for (const double v : list.values) {
      if (numbers == TreeNumbers::kShortest) {
        seq.push_back(shortest_text(v));  // a string, written plain
      } else {
        seq.push_back(v);
      }
    }
    seq.SetStyle(YAML::EmitterStyle::Flow);
    // Node::operator[] gives a reference into the tree: walk it with reset() so that each step
    // names the child of the last, not a copy.
    YAML::Node node;
    node.reset(root);
    for (const std::string& key : list.path) {
      YAML::Node child = node[key];
      node.reset(child);
    }
    node = seq;
  }
  YAML::Emitter em;
  em << root;
  return std::string(em.c_str()) + "\n";
}

}  // namespace

std::optional<std::string> checked_merge(const std::string& config_text,
                                         const std::string& line_merged,
                                         const std::vector<TreeList>& lists, TreeNumbers numbers,
                                         const std::string& name, const Carries& carries,
                                         std::string& why) {
  why = merge_problem(line_merged, name, carries);
  if (why.empty()) return line_merged;
  std::string fallback;
  try {
    fallback = round_trip(config_text, lists, numbers);
  } catch (const YAML::Exception&) {
  }
  if (!fallback.empty() && merge_problem(fallback, name, carries).empty()) return fallback;
  return std::nullopt;
}

}  // namespace armctl::yaml_merge
