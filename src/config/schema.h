// The configuration's schema, written once: every key of every section with the member it
// fills, what it accepts, its unit, its reload class and any remark. Everything that must know
// the fields walks this one list with a visitor (the pattern of Drake's Serialize/Visit):
//   - the YAML reader (config.cpp): the key set each section admits, and each value's check;
//   - the reload classification (config_changes, reload.h): which keys differ between two
//     configurations, and whether each may change live, only while the arm does not move, or
//     only by a restart;
//   - the gains' JSON of status and tune, and the tuner's gain names;
//   - the README's configuration table (config_reference.cpp; a test checks the README).
// A member added to a section struct and not in the schema fails the build (the static_asserts
// below), so no new field is ever silently live-reloadable.
// The schema's parts: config/schema_vocabulary.h (FieldDoc, the rules, the words) and
// config/schema_sections.h (every section's keys); this header checks that they are complete
// and gives the rest what it uses of them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "config/config.h"
#include "config/field_count.h"
#include "config/schema_sections.h"
#include "config/schema_vocabulary.h"

namespace armctl {

// The number of entries of a section's schema, at compile time.
struct SchemaCounter {
  std::size_t n = 0;
  template <class S, class T, class R>
  constexpr void real(T S::*, const FieldDoc&, R) {
    ++n;
  }
  template <class S, class T, class R>
  constexpr void integer(T S::*, const FieldDoc&, R) {
    ++n;
  }
  template <class S>
  constexpr void boolean(bool S::*, const FieldDoc&) {
    ++n;
  }
  template <class S>
  constexpr void text(std::string S::*, const FieldDoc&) {
    ++n;
  }
  template <class S, class E>
  constexpr void choice(E S::*, const FieldDoc&, std::span<const Word<E>>) {
    ++n;
  }
  template <class S, class T>
  constexpr void custom(T S::*, const FieldDoc&, Custom) {
    ++n;
  }
  template <class S, class T>
  constexpr void section(T S::*, const char*) {
    ++n;
  }
};
template <class S>
[[nodiscard]] constexpr std::size_t schema_entries() {
  SchemaCounter c;
  Schema<S>::visit(c);
  return c.n;
}

// Every member of every section is in the schema. Config's own five (source_path, hash, text,
// trajectory_source, trajectory_text) are the files', not keys. hal.comedi and plant.faults are
// compared whole (restart), so a member added to ComediConfig or InjectedFault is covered without
// an entry here.
static_assert(schema_entries<Config>() + 5 == field_count<Config>(), "a section not in Schema");
static_assert(schema_entries<LoopConfig>() == field_count<LoopConfig>(),
              "a member of LoopConfig is not in its Schema: give it a key and a reload class");
static_assert(schema_entries<RunConfig>() == field_count<RunConfig>(),
              "a member of RunConfig is not in its Schema: give it a key and a reload class");
static_assert(schema_entries<HalConfig>() == field_count<HalConfig>(),
              "a member of HalConfig is not in its Schema: give it a key and a reload class");
static_assert(schema_entries<RigParams>() == field_count<RigParams>(),
              "a member of RigParams is not in its Schema: give it a key and a reload class");
static_assert(schema_entries<PlantConfig>() == field_count<PlantConfig>(),
              "a member of PlantConfig is not in its Schema: give it a key and a reload class");
static_assert(schema_entries<UnmodeledConfig>() == field_count<UnmodeledConfig>(),
              "a member of UnmodeledConfig is not in its Schema: give it a key and a reload class");
static_assert(
    schema_entries<ControllerConfig>() == field_count<ControllerConfig>(),
    "a member of ControllerConfig is not in its Schema: give it a key and a reload class");
static_assert(
    schema_entries<SyntheticVelocityGains>() == field_count<SyntheticVelocityGains>(),
    "a member of SyntheticVelocityGains is not in its Schema: give it a key and a reload class");
static_assert(
    schema_entries<InverseDynamicsGains>() == field_count<InverseDynamicsGains>(),
    "a member of InverseDynamicsGains is not in its Schema: give it a key and a reload class");
static_assert(
    schema_entries<TrajectoryConfig>() == field_count<TrajectoryConfig>(),
    "a member of TrajectoryConfig is not in its Schema: give it a key and a reload class");
static_assert(
    schema_entries<LemniscateParams>() == field_count<LemniscateParams>(),
    "a member of LemniscateParams is not in its Schema: give it a key and a reload class");
static_assert(schema_entries<WaypointsParams>() == field_count<WaypointsParams>(),
              "a member of WaypointsParams is not in its Schema: give it a key and a reload class");
static_assert(schema_entries<ApproachConfig>() == field_count<ApproachConfig>(),
              "a member of ApproachConfig is not in its Schema: give it a key and a reload class");
static_assert(schema_entries<LimitsConfig>() == field_count<LimitsConfig>(),
              "a member of LimitsConfig is not in its Schema: give it a key and a reload class");
static_assert(schema_entries<TelemetryConfig>() == field_count<TelemetryConfig>(),
              "a member of TelemetryConfig is not in its Schema: give it a key and a reload class");
static_assert(schema_entries<BlackBoxConfig>() == field_count<BlackBoxConfig>(),
              "a member of BlackBoxConfig is not in its Schema: give it a key and a reload class");
static_assert(schema_entries<SocketConfig>() == field_count<SocketConfig>(),
              "a member of SocketConfig is not in its Schema: give it a key and a reload class");

// ---- what the schema gives the rest ---------------------------------------------------------

// A key whose value differs between two configurations, and when it may change.
struct FieldChange {
  std::string key;  // "loop.period_s"
  Reload reload;
};
// Every key that differs between a and b, in schema order.
[[nodiscard]] std::vector<FieldChange> config_changes(const Config& a, const Config& b);

// How the arm stands when a reload comes: what may change depends on it.
enum class ArmMotion : std::uint8_t {
  kStill,   // Ready or Fault: 0 V, nothing driven
  kHeld,    // Holding: driven, at rest on a constant reference
  kMoving,  // Approaching, Running, Stopping, Releasing
};
// Why `next` may not replace `running` by a reload now, or nullopt if it may: the first key
// that differs and needs a restart ("loop.period_s differs and needs a restart; nothing was
// applied"), else, while the arm moves, the first Ready-only key that differs.
[[nodiscard]] std::optional<std::string> reload_refusal(const Config& running, const Config& next,
                                                        ArmMotion motion);

// The README's configuration reference: a Markdown table, one row per key.
[[nodiscard]] std::string config_reference_markdown();

// Calls f(key, gain) for each gain of a gains section (Kp, Ki, A, Ko or Kp, Kv), in schema
// order; gain is a Vec2& (const if g is). For the status's and the tuner's JSON and the tuner's
// gain names.
namespace schema_detail {
template <class Gains, class F>
struct GainVisitor {
  Gains& g;
  F& f;
  template <class S, class R>
  void real(Vec2 S::*m, const FieldDoc& d, R) {
    f(d.key, g.*m);
  }
  template <class S>
  void custom(Vec2 S::*m, const FieldDoc& d, Custom) {
    f(d.key, g.*m);
  }
};
}  // namespace schema_detail

template <class Gains, class F>
void for_each_gain(Gains& g, F&& f) {
  schema_detail::GainVisitor<Gains, F> v{g, f};
  Schema<std::remove_const_t<Gains>>::visit(v);
}

}  // namespace armctl
