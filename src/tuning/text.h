// Small text helpers of the tuning room: the shortest round-trip number, list splitting and a
// strict decimal parser (std::from_chars; no locale, no hex, no inf/nan).
#pragma once

#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "model/rig_params.h"

namespace armctl::tuning_text {

// Shortest text that reads back as the same double (so a fragment reproduces the run exactly).
inline std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

inline std::string pair_text(const Vec2& v) { return "[" + num(v(0)) + ", " + num(v(1)) + "]"; }

inline std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t p = s.find(sep, start);
    out.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) return out;
    start = p + 1;
  }
}

inline std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

inline bool parse_double(const std::string& text, double& v) {
  const std::string t = trim(text);
  if (t.empty()) return false;
  const char* first = t.data();
  if (*first == '+') ++first;
  const auto r = std::from_chars(first, t.data() + t.size(), v);
  return r.ec == std::errc() && r.ptr == t.data() + t.size() && std::isfinite(v);
}

}  // namespace armctl::tuning_text
