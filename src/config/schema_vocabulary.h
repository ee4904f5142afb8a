// The schema's vocabulary: what a key's entry says (FieldDoc: its key, what it accepts, its
// unit, its reload class), the rules a value must pass, the words of each choice, and Schema<S>,
// the list of a section's keys (config/schema_sections.h specialises it for every section).
//
// A visitor V provides, each a template over the section S and the member type T:
//   real(T S::*, const FieldDoc&, RealRule)      double, Vec2 or std::array<double, N>
//   integer(T S::*, const FieldDoc&, IntRule)    int or std::uint64_t
//   boolean(bool S::*, const FieldDoc&)
//   text(std::string S::*, const FieldDoc&)
//   choice(E S::*, const FieldDoc&, std::span<const Word<E>>)   an enum, one of the words
//   custom(T S::*, const FieldDoc&, Custom)      read by its own code in config.cpp
//   section(T S::*, const char* key)             a nested section: Schema<T>::visit
#pragma once

#include <cstdint>
#include <string>

#include "config/config.h"

namespace armctl {

// When a changed key takes effect on a reload.
enum class Reload : std::uint8_t {
  kLive,     // between two ticks, in any state
  kHeld,     // while the arm stands: Ready or Holding (a new trajectory, approached from there)
  kReady,    // only in Ready: the controller is rebuilt (moving or holding refuse it: a jump)
  kRestart,  // never by a reload: it names the key and applies nothing
};
[[nodiscard]] constexpr const char* to_string(Reload r) noexcept {
  switch (r) {
    case Reload::kLive:
      return "live";
    case Reload::kHeld:
      return "Ready, Holding";
    case Reload::kReady:
      return "Ready";
    case Reload::kRestart:
      return "restart";
  }
  return "restart";
}

struct FieldDoc {
  const char* key;
  // What the field accepts, as an error says it ("expected <this>, got X"). For a list of N
  // numbers the reader says "N <this>"; for a choice the words are listed instead.
  const char* accepts;
  const char* unit;  // "" when it has none
  Reload reload;
  const char* note = "";               // a remark on the reload ("xi rescaled", "start only")
  const char* default_text = nullptr;  // when the default is not the member's initial value
};

using RealRule = bool (*)(double);
using IntRule = bool (*)(long long);

template <typename E>
struct Word {
  const char* word;
  E value;
};

// Fields whose reading needs more than one value's check, each read by its own function.
enum class Custom : std::uint8_t {
  kLoopCpu,         // "auto", a CPU index or -1
  kSocketMode,      // an octal string
  kFilterPole,      // A: 0 < a T < 2, T = loop.period_s
  kComedi,          // hal.comedi: device, board and the channel lists (docs/rig.md)
  kFaults,          // plant.faults: the injected faults, sim backend only
  kWaypoints,       // trajectory.waypoints.points_m: a list of [x, y] pairs
  kTrajectoryFile,  // trajectory.file: a CSV path, read with the configuration
  kJointFourier,    // trajectory.joint_fourier: per-joint coefficient lists in degrees
};

template <typename S>
struct Schema;  // specialised below for each section: static void visit(V&)

namespace schema_rules {
constexpr bool positive(double v) { return v > 0.0; }
constexpr bool non_negative(double v) { return v >= 0.0; }
constexpr bool any(double) { return true; }
}  // namespace schema_rules

inline constexpr Word<RealtimePolicy> kRealtimeWords[] = {{"enforce", RealtimePolicy::kEnforce},
                                                          {"warn", RealtimePolicy::kWarn}};
inline constexpr Word<VoltagePolicy> kVoltagePolicyWords[] = {
    {"saturate", VoltagePolicy::kSaturate}, {"fault", VoltagePolicy::kFault}};
inline constexpr Word<HalBackend> kHalBackendWords[] = {{"sim", HalBackend::kSim},
                                                        {"comedi", HalBackend::kComedi}};
inline constexpr Word<ComediBoard> kComediBoardWords[] = {{"s626", ComediBoard::kS626},
                                                          {"generic", ComediBoard::kGeneric}};
inline constexpr Word<ApproachMode> kApproachWords[] = {{"smooth", ApproachMode::kSmooth},
                                                        {"none", ApproachMode::kNone}};
inline constexpr Word<TrajectoryKind> kTrajectoryKindWords[] = {
    {to_string(TrajectoryKind::kCircle), TrajectoryKind::kCircle},
    {to_string(TrajectoryKind::kLemniscate), TrajectoryKind::kLemniscate},
    {to_string(TrajectoryKind::kWaypoints), TrajectoryKind::kWaypoints},
    {to_string(TrajectoryKind::kFile), TrajectoryKind::kFile},
    {to_string(TrajectoryKind::kJointFourier), TrajectoryKind::kJointFourier}};
inline constexpr Word<WaypointMode> kWaypointModeWords[] = {
    {"minimum_jerk", WaypointMode::kMinimumJerk}, {"spline", WaypointMode::kSpline}};
inline constexpr Word<ControllerKind> kControllerWords[] = {
    {"synthetic-velocity", ControllerKind::kSyntheticVelocity},
    {"inverse-dynamics", ControllerKind::kInverseDynamics}};

// A controller's name as controller.type spells it ("synthetic-velocity").
[[nodiscard]] constexpr const char* controller_name(ControllerKind kind) {
  for (const auto& w : kControllerWords) {
    if (w.value == kind) return w.word;
  }
  return "unknown";
}
// The section of controller: that holds a controller's gains ("synthetic_velocity").
[[nodiscard]] constexpr const char* gain_section(ControllerKind kind) {
  return kind == ControllerKind::kSyntheticVelocity ? "synthetic_velocity" : "inverse_dynamics";
}
// Every controller's name, `between` each two ("synthetic-velocity or inverse-dynamics").
[[nodiscard]] inline std::string controller_names(const std::string& between) {
  std::string out;
  for (const auto& w : kControllerWords) out += (out.empty() ? "" : between) + w.word;
  return out;
}

}  // namespace armctl
