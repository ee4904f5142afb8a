// Reading a YAML file line by line, for the merges that rewrite one key and keep every comment
// and the layout (tuning/gains_yaml.cpp: gains; identification/theta_fragment.cpp: theta).
// Plain block mappings only; a merge falls back to a YAML round trip for what these do not
// follow (flow mappings, anchors).
#pragma once

#include <cctype>
#include <string>

namespace armctl::yaml_lines {

// The number of leading spaces.
inline int indent_of(const std::string& l) {
  const auto p = l.find_first_not_of(' ');
  return static_cast<int>(p == std::string::npos ? l.size() : p);
}

inline bool blank_or_comment(const std::string& l) {
  const auto p = l.find_first_not_of(" \t\r");
  return p == std::string::npos || l[p] == '#';
}

// "  key: rest" -> key, rest; false if the line is not a plain block-mapping key.
inline bool split_key(const std::string& l, std::string& key, std::string& rest) {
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

// Where a comment starts in s from column `from` (npos if none): a '#' at the start or after a
// space, outside quotes.
inline std::size_t comment_start(const std::string& s, std::size_t from = 0) {
  char quote = 0;
  for (std::size_t i = from; i < s.size(); ++i) {
    const char c = s[i];
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#' && (i == 0 || s[i - 1] == ' ' || s[i - 1] == '\t')) {
      return i;
    }
  }
  return std::string::npos;
}

}  // namespace armctl::yaml_lines
