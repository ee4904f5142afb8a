// The telemetry CSV's columns, in their order: the one list that the writer (telemetry_csv.cpp:
// the header and every row), the reader (analysis/telemetry_read.cpp: which columns it needs,
// which field each fills) and the README's "Telemetry columns" (tests/unit/
// test_telemetry_columns.cpp compares them) follow, so that they cannot disagree.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

#include "runtime/tick_record.h"

namespace armctl {

// One element of a Pair member: column q2 is {&TickRecord::q, 1}.
struct PairElement {
  Pair TickRecord::*pair;
  std::size_t index;  // 0 or 1
};

// The TickRecord member a column holds. Its type decides how the cell is written (what printf
// is given, printf_value) and read back (analysis/telemetry_read.cpp).
using TickField =
    std::variant<std::uint64_t TickRecord::*, double TickRecord::*, PairElement,
                 float TickRecord::*, LoopState TickRecord::*, FaultCode TickRecord::*,
                 std::uint32_t TickRecord::*, bool TickRecord::*>;

// Calls visitor with what field holds (a member pointer or a PairElement), as std::visit would
// but without its path that throws bad_variant_access: a TickField (member pointers, a
// PairElement) is never valueless, and the writer, noexcept, must not seem to throw.
template <std::size_t kAlternative = 0, typename Visitor>
constexpr decltype(auto) visit_field(const TickField& field, Visitor&& visitor) {
  if constexpr (kAlternative + 1 < std::variant_size_v<TickField>) {
    if (field.index() != kAlternative) {
      return visit_field<kAlternative + 1>(field, visitor);
    }
  }
  return visitor(*std::get_if<kAlternative>(&field));
}

// What a reader of the CSV may count on.
enum class ColumnPresence : std::uint8_t {
  kRequired,  // always written; a file without it is not armctl telemetry (the reader refuses)
  kOptional,  // always written, but a file without it is read: the field keeps its default
  kTiming,    // the daemon's timing columns, written only with timing (not by `armctl
              // simulate`), the table's last; read only when they are all in the header
};

struct TelemetryColumn {
  std::string_view name;  // as in the header
  std::string_view unit;  // SI, spelled as the README spells it; empty for none
  TickField field;
  // One printf conversion for the value printf_value gives; checked against the field's type
  // below (a format that is not a literal is not checked by the compiler).
  const char* format;
  ColumnPresence presence;
};

// Units as the README writes them (the header names carry ASCII suffixes: exec_us).
inline constexpr std::string_view kMicroseconds = "\u00b5s";  // µs
inline constexpr std::string_view kSquareMetres = "m\u00b2";  // m²

// The formats: 9 significant digits for angles and positions, 6 for voltages, velocities and
// det J, the timing to 1 ns; changing one changes every file written after.
inline constexpr TelemetryColumn kTelemetryColumns[] = {
    {"tick", "", &TickRecord::tick, "%llu", ColumnPresence::kRequired},
    {"t", "s", &TickRecord::t_s, "%.6f", ColumnPresence::kRequired},
    {"state", "", &TickRecord::state, "%s", ColumnPresence::kRequired},  // by name: "Running"
    {"fault", "", &TickRecord::fault, "%d", ColumnPresence::kOptional},  // the FaultCode's number
    {"warning", "", &TickRecord::warning, "%d", ColumnPresence::kOptional},  // Ready's limit
    {"config_version", "", &TickRecord::config_version, "%u", ColumnPresence::kOptional},
    {"config_applied", "", &TickRecord::config_applied, "%d", ColumnPresence::kOptional},  // 0, 1
    {"q1", "rad", PairElement{&TickRecord::q, 0}, "%.9g", ColumnPresence::kOptional},
    {"q2", "rad", PairElement{&TickRecord::q, 1}, "%.9g", ColumnPresence::kOptional},
    {"y1", "m", PairElement{&TickRecord::y, 0}, "%.9g", ColumnPresence::kRequired},
    {"y2", "m", PairElement{&TickRecord::y, 1}, "%.9g", ColumnPresence::kRequired},
    {"yd1", "m", PairElement{&TickRecord::yd, 0}, "%.9g", ColumnPresence::kRequired},
    {"yd2", "m", PairElement{&TickRecord::yd, 1}, "%.9g", ColumnPresence::kRequired},
    {"u1", "V", PairElement{&TickRecord::u, 0}, "%.6g", ColumnPresence::kRequired},
    {"u2", "V", PairElement{&TickRecord::u, 1}, "%.6g", ColumnPresence::kRequired},
    {"ec", "m", &TickRecord::ec_m, "%.9g", ColumnPresence::kRequired},
    {"ec_true", "m", &TickRecord::ec_true_m, "%.9g", ColumnPresence::kOptional},
    {"etrack", "m", &TickRecord::etrack_m, "%.9g", ColumnPresence::kOptional},
    {"det_j", kSquareMetres, &TickRecord::det_j, "%.6g", ColumnPresence::kOptional},
    {"omega_d1", "rad/s", PairElement{&TickRecord::omega_d, 0}, "%.6g", ColumnPresence::kOptional},
    {"omega_d2", "rad/s", PairElement{&TickRecord::omega_d, 1}, "%.6g", ColumnPresence::kOptional},
    {"theta1", "rad/s", PairElement{&TickRecord::theta, 0}, "%.6g", ColumnPresence::kOptional},
    {"theta2", "rad/s", PairElement{&TickRecord::theta, 1}, "%.6g", ColumnPresence::kOptional},
    {"xi1", "rad", PairElement{&TickRecord::xi, 0}, "%.9g", ColumnPresence::kOptional},
    {"xi2", "rad", PairElement{&TickRecord::xi, 1}, "%.9g", ColumnPresence::kOptional},
    {"qd1", "rad", PairElement{&TickRecord::qd, 0}, "%.9g", ColumnPresence::kOptional},
    {"qd2", "rad", PairElement{&TickRecord::qd, 1}, "%.9g", ColumnPresence::kOptional},
    {"qdot_est1", "rad/s", PairElement{&TickRecord::qdot_est, 0}, "%.6g",
     ColumnPresence::kOptional},
    {"qdot_est2", "rad/s", PairElement{&TickRecord::qdot_est, 1}, "%.6g",
     ColumnPresence::kOptional},
    {"wake_latency_us", kMicroseconds, &TickRecord::wake_latency_us, "%.3f",
     ColumnPresence::kTiming},
    {"exec_us", kMicroseconds, &TickRecord::exec_us, "%.3f", ColumnPresence::kTiming},
};
inline constexpr std::size_t kTelemetryColumnCount = std::size(kTelemetryColumns);

// The index of the column of that name; a name the table lacks does not compile where a
// constant is needed.
consteval std::size_t telemetry_column_index(std::string_view name) {
  for (std::size_t i = 0; i < kTelemetryColumnCount; ++i) {
    if (kTelemetryColumns[i].name == name) return i;
  }
  throw "no telemetry column of that name";
}

// ---- what printf is given for a field's value ------------------------------------------------

[[nodiscard]] inline unsigned long long printf_value(const TickRecord& r,
                                                     std::uint64_t TickRecord::*f) noexcept {
  return r.*f;
}
[[nodiscard]] inline double printf_value(const TickRecord& r, double TickRecord::*f) noexcept {
  return r.*f;
}
[[nodiscard]] inline double printf_value(const TickRecord& r, PairElement e) noexcept {
  return (r.*e.pair)[e.index];
}
// A float goes to printf as a double (a variadic argument is promoted so anyway).
[[nodiscard]] inline double printf_value(const TickRecord& r, float TickRecord::*f) noexcept {
  return static_cast<double>(r.*f);
}
[[nodiscard]] inline const char* printf_value(const TickRecord& r,
                                              LoopState TickRecord::*f) noexcept {
  return to_string(r.*f);
}
[[nodiscard]] inline int printf_value(const TickRecord& r, FaultCode TickRecord::*f) noexcept {
  return static_cast<int>(r.*f);
}
[[nodiscard]] inline unsigned printf_value(const TickRecord& r,
                                           std::uint32_t TickRecord::*f) noexcept {
  return r.*f;
}
[[nodiscard]] inline int printf_value(const TickRecord& r, bool TickRecord::*f) noexcept {
  return r.*f ? 1 : 0;
}

// The column's value in r printed by its format into out[0, cap): snprintf's contract (at
// most cap - 1 characters and a NUL; returns the length the whole cell would have). Neither
// allocates nor throws for these conversions.
inline int format_telemetry_cell(char* out, std::size_t cap, const TelemetryColumn& c,
                                 const TickRecord& r) noexcept {
  return visit_field(c.field, [&](auto field) {
    return std::snprintf(out, cap, c.format, printf_value(r, field));
  });
}

// ---- the table's own checks, at compile time ---------------------------------------------------

namespace telemetry_columns_detail {

// True if conversion (a length modifier and a letter) takes an Arg, among those the table uses.
template <typename Arg>
constexpr bool conversion_takes(std::string_view conversion) {
  if constexpr (std::is_same_v<Arg, unsigned long long>) {
    return conversion == "llu";
  } else if constexpr (std::is_same_v<Arg, double>) {
    return conversion == "f" || conversion == "g" || conversion == "e";
  } else if constexpr (std::is_same_v<Arg, const char*>) {
    return conversion == "s";
  } else if constexpr (std::is_same_v<Arg, int>) {
    return conversion == "d";
  } else if constexpr (std::is_same_v<Arg, unsigned>) {
    return conversion == "u";
  } else {
    return false;
  }
}

// True if format is exactly one printf conversion ('%', flags, width, precision, then the
// conversion) that takes an Arg.
template <typename Arg>
constexpr bool format_takes(std::string_view format) {
  if (format.empty() || format.front() != '%') return false;
  const std::size_t conversion = format.find_first_not_of("0123456789.-+ #", 1);
  return conversion != std::string_view::npos && conversion_takes<Arg>(format.substr(conversion));
}

consteval bool formats_suit_their_fields() {
  for (const TelemetryColumn& c : kTelemetryColumns) {
    const bool ok = visit_field(c.field, [&](auto field) {
      using Arg = decltype(printf_value(std::declval<const TickRecord&>(), field));
      return format_takes<Arg>(c.format);
    });
    if (!ok) return false;
  }
  return true;
}

consteval bool names_unique_and_plain() {
  for (std::size_t i = 0; i < kTelemetryColumnCount; ++i) {
    const std::string_view name = kTelemetryColumns[i].name;
    // The reader splits on commas and never unquotes.
    if (name.empty() || name.find_first_of(", \r\n\"") != std::string_view::npos) return false;
    for (std::size_t j = 0; j < i; ++j) {
      if (kTelemetryColumns[j].name == name) return false;
    }
  }
  return true;
}

consteval bool timing_columns_last() {
  bool timing = false;
  for (const TelemetryColumn& c : kTelemetryColumns) {
    if (timing && c.presence != ColumnPresence::kTiming) return false;
    timing = c.presence == ColumnPresence::kTiming;
  }
  return timing;
}

consteval bool pair_indices_in_range() {
  for (const TelemetryColumn& c : kTelemetryColumns) {
    const PairElement* e = std::get_if<PairElement>(&c.field);
    if (e != nullptr && (e->pair == nullptr || e->index >= std::tuple_size_v<Pair>)) return false;
  }
  return true;
}

}  // namespace telemetry_columns_detail

#if !defined(ARMCTL_SANITIZED)
// Not in a sanitizer build: g++'s UBSan instruments the null test inside std::get_if, which is
// then no constant expression. Every build without sanitizers (CI has one) checks these two.
static_assert(telemetry_columns_detail::formats_suit_their_fields(),
              "a column's printf format does not take its field's printf_value");
static_assert(telemetry_columns_detail::pair_indices_in_range(), "a PairElement out of range");
#endif
static_assert(telemetry_columns_detail::names_unique_and_plain(),
              "column names must be unique, non-empty, without commas, spaces or quotes");
// A row without timing is a row with timing cut before them (`armctl simulate`, the README).
static_assert(telemetry_columns_detail::timing_columns_last(),
              "the timing columns must be the table's last");

}  // namespace armctl
