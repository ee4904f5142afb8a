// What the schema gives beyond the reader: the keys that differ between two configurations
// (the reload classification) and the README's configuration table.
#include <array>
#include <cstdio>
#include <sstream>
#include <string>
#include <type_traits>

#include "config/schema.h"

namespace armctl {

namespace {

std::string join(const std::string& path, const char* key) {
  return path.empty() ? std::string(key) : path + "." + key;
}

// Every key of a section whose value differs between a and b.
template <class S>
struct Differ {
  const S& a;
  const S& b;
  std::string path;
  std::vector<FieldChange>& out;

  template <class T>
  void compare(T S::*m, const FieldDoc& d) {
    if (!(a.*m == b.*m)) out.push_back({join(path, d.key), d.reload});
  }
  template <class T, class R>
  void real(T S::*m, const FieldDoc& d, R) {
    compare(m, d);
  }
  template <class T, class R>
  void integer(T S::*m, const FieldDoc& d, R) {
    compare(m, d);
  }
  void boolean(bool S::*m, const FieldDoc& d) { compare(m, d); }
  void text(std::string S::*m, const FieldDoc& d) { compare(m, d); }
  template <class E>
  void choice(E S::*m, const FieldDoc& d, std::span<const Word<E>>) {
    compare(m, d);
  }
  template <class T>
  void custom(T S::*m, const FieldDoc& d, Custom) {
    compare(m, d);
  }
  template <class T>
  void section(T S::*m, const char* key) {
    Differ<T> sub{a.*m, b.*m, join(path, key), out};
    Schema<T>::visit(sub);
  }
};

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

template <class T>
std::string value_text(const T& v) {
  if constexpr (std::is_same_v<T, double>) {
    return number_text(v);
  } else if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_integral_v<T>) {
    return std::to_string(v);
  } else if constexpr (std::is_same_v<T, std::string>) {
    return v.empty() ? "\"\"" : v;
  } else if constexpr (std::is_same_v<T, Vec2>) {
    return "[" + number_text(v(0)) + ", " + number_text(v(1)) + "]";
  } else {
    return "";  // a list or a structure: its FieldDoc gives default_text (a test checks)
  }
}

// A table cell: Markdown's column bar escaped.
std::string cell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

// One row per key: key, what it accepts, unit, default, reload class.
template <class S>
struct ReferenceRows {
  const S& defaults;
  std::string path;
  std::ostringstream& out;

  void row(const FieldDoc& d, const std::string& accepts, const std::string& default_text) {
    std::string reload = to_string(d.reload);
    if (*d.note != '\0') reload += std::string(" (") + d.note + ")";
    out << "| `" << join(path, d.key) << "` | " << cell(accepts) << " | " << cell(d.unit) << " | "
        << cell(d.default_text ? d.default_text : default_text) << " | " << reload << " |\n";
  }
  template <class T>
  std::string default_of(T S::*m, const FieldDoc& d) {
    if (d.default_text != nullptr) return d.default_text;
    return value_text(defaults.*m);
  }
  template <class T, class R>
  void real(T S::*m, const FieldDoc& d, R) {
    std::string accepts = d.accepts;
    if constexpr (std::is_same_v<T, Vec2>) {
      accepts = "2 " + accepts;
    } else if constexpr (!std::is_same_v<T, double>) {
      accepts = std::to_string(std::tuple_size_v<T>) + " " + accepts;
    }
    row(d, accepts, default_of(m, d));
  }
  template <class T, class R>
  void integer(T S::*m, const FieldDoc& d, R) {
    row(d, d.accepts, default_of(m, d));
  }
  void boolean(bool S::*m, const FieldDoc& d) { row(d, d.accepts, default_of(m, d)); }
  void text(std::string S::*m, const FieldDoc& d) { row(d, d.accepts, default_of(m, d)); }
  template <class E>
  void choice(E S::*m, const FieldDoc& d, std::span<const Word<E>> words) {
    std::string accepts = "one of ";
    std::string default_text;
    for (const auto& w : words) {
      accepts += (accepts.size() > 7 ? " | " : "") + std::string(w.word);
      if (w.value == defaults.*m) default_text = w.word;
    }
    row(d, accepts, default_text);
  }
  template <class T>
  void custom(T S::*m, const FieldDoc& d, Custom) {
    std::string accepts = d.accepts;
    if constexpr (std::is_same_v<T, Vec2>) accepts = "2 " + accepts;
    if constexpr (std::is_same_v<T, Vec2> || std::is_integral_v<T>) {
      row(d, accepts, default_of(m, d));
    } else {
      row(d, accepts, d.default_text ? d.default_text : "");
    }
  }
  template <class T>
  void section(T S::*m, const char* key) {
    ReferenceRows<T> sub{defaults.*m, join(path, key), out};
    Schema<T>::visit(sub);
  }
};

}  // namespace

std::vector<FieldChange> config_changes(const Config& a, const Config& b) {
  std::vector<FieldChange> out;
  Differ<Config> d{a, b, "", out};
  Schema<Config>::visit(d);
  return out;
}

std::optional<std::string> reload_refusal(const Config& running, const Config& next,
                                          ArmMotion motion) {
  std::vector<FieldChange> changes = config_changes(running, next);
  // plant.* is the simulated arm: on the rig's backend nothing reads it, so no change of it
  // needs a restart (a change of backend is hal.backend's, restart-only itself).
  if (running.hal.backend != HalBackend::kSim && next.hal.backend == running.hal.backend) {
    std::erase_if(changes, [](const FieldChange& c) { return c.key.rfind("plant.", 0) == 0; });
  }
  for (const FieldChange& c : changes) {
    if (c.reload == Reload::kRestart)
      return c.key + " differs and needs a restart; nothing was applied";
  }
  if (motion == ArmMotion::kStill) return std::nullopt;
  for (const FieldChange& c : changes) {
    if (c.reload == Reload::kReady) {
      return c.key + (motion == ArmMotion::kHeld
                          ? " cannot change while Holding; release first (nothing was applied)"
                          : " cannot change while the arm moves; stop and release first "
                            "(nothing was applied)");
    }
    if (c.reload == Reload::kHeld && motion == ArmMotion::kMoving) {
      return c.key + " cannot change while the arm moves; stop first (nothing was applied)";
    }
  }
  return std::nullopt;
}

std::string config_reference_markdown() {
  static const Config defaults;
  std::ostringstream out;
  out << "| key | accepts | unit | default | reload |\n|---|---|---|---|---|\n";
  ReferenceRows<Config> rows{defaults, "", out};
  Schema<Config>::visit(rows);
  return out.str();
}

}  // namespace armctl
