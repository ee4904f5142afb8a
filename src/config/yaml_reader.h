// The YAML reader's checks of one value each (a number, an integer, a boolean, a string, a
// choice, a list of numbers) and of a section's key set. Every error names file:line:column,
// the key path and what was expected; all errors of a file are collected together. Used by
// config.cpp (the schema's visitor) and config_custom.cpp (the fields that need their own code).
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <functional>
#include <set>
#include <span>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "base/numbers.h"
#include "config/input_file.h"
#include "config/schema.h"
#include "model/kinematics.h"

namespace armctl::config_yaml {

// Renders a node compactly for "got ..." in messages.
inline std::string render(const YAML::Node& n) {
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

// Checks one value or one section's keys at a time, collecting every error with its position.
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

  template <typename I>
  void integer(const YAML::Node& parent, const std::string& path, const char* key, I& out,
               const std::function<bool(long long)>& ok, const char* expected) {
    const YAML::Node n = parent[key];
    if (!n.IsDefined()) return;
    long long v;
    if (!as_int(n, v) || !ok(v)) {
      error(n.Mark(), join(path, key), std::string("expected ") + expected + ", got " + render(n));
      return;
    }
    out = static_cast<I>(v);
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
              std::span<const Word<E>> words, E& out) {
    std::vector<std::string> names;
    names.reserve(words.size());
    for (const auto& w : words) names.emplace_back(w.word);
    std::string word;
    choice(parent, path, key, names, word);
    for (const auto& w : words)
      if (word == w.word) out = w.value;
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

  // A list of min..max numbers (the node itself, not a key of it), each passing ok. false (after
  // reporting) if it is not one.
  bool number_list(const YAML::Node& n, const std::string& path, std::size_t min, std::size_t max,
                   std::vector<double>& out, const std::function<bool(double)>& ok,
                   const char* what) {
    bool good = n.IsSequence() && n.size() >= min && n.size() <= max;
    std::vector<double> v(good ? n.size() : 0);
    for (std::size_t i = 0; good && i < v.size(); ++i) good = as_double(n[i], v[i]) && ok(v[i]);
    if (!good) {
      const std::string count =
          min == max ? std::to_string(min) : std::to_string(min) + ".." + std::to_string(max);
      error(n.Mark(), path, "expected a list of " + count + " " + what + ", got " + render(n));
      return false;
    }
    out = std::move(v);
    return true;
  }

  const std::string& file() const { return file_; }
  [[nodiscard]] bool errors_empty() const { return errors_.empty(); }

 private:
  // A number or a boolean is written plainly: "80" in quotes is a string, and a string where a
  // number belongs is a mistake to name, not to guess at (yaml-cpp tags a plain scalar "?").
  static bool plain(const YAML::Node& n) { return n.IsScalar() && n.Tag() == "?"; }
  static bool as_double(const YAML::Node& n, double& v) {
    if (!plain(n)) return false;
    // A finite decimal ("1e-3"; not ".inf" or ".nan": a configuration must be finite).
    return parse_number(n.Scalar(), v);
  }
  // Base 10 only: no octal "02000", no "0x10".
  static bool as_int(const YAML::Node& n, long long& v) {
    return plain(n) && parse_number(n.Scalar(), v);
  }

  std::string file_;
  std::vector<std::string>& errors_;
};

}  // namespace armctl::config_yaml
