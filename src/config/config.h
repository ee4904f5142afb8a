// The whole configuration as one validated, immutable value. Built off the loop thread from a
// YAML file; every error names file:line:column, the key path and what was expected, and all
// errors of a file are reported together (see load_config).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "control/controller.h"
#include "control/inverse_dynamics.h"
#include "control/synthetic_velocity.h"
#include "hal/comedi_config.h"
#include "hal/sim/sim_config.h"
#include "model/rig_params.h"
#include "model/trajectory.h"

namespace armctl {

enum class RealtimePolicy : std::uint8_t { kEnforce, kWarn };
enum class VoltagePolicy : std::uint8_t { kSaturate, kFault };

struct LoopConfig {
  double period_s = 1e-3;  // T [s]
  int priority = 80;       // SCHED_FIFO priority of the loop thread only
  // loop.cpu: auto picks the last CPU the process may use when it may use more than one
  // (none on one CPU); -1: not pinned; else that CPU. The daemon's other threads run on the
  // CPUs the process may use minus the loop's (see runtime/cpu_sets.h).
  static constexpr int kCpuAuto = -2;
  int cpu = kCpuAuto;
  RealtimePolicy realtime = RealtimePolicy::kWarn;
  int overrun_limit = 3;  // consecutive overruns that make a fault
  // A tick that wakes this long after its deadline is a fault (kStalled): the loop was stopped
  // (SIGSTOP, a debugger, a hung CPU) for longer than the arm may go uncontrolled [ms].
  double stall_limit_ms = 20.0;
};

// run.approach: how `start` enters the trajectory. smooth: a minimum-jerk move from where the
// tip rests to the trajectory's start state (approach.*), then the trajectory's clock starts.
// none: the trajectory from t = 0 at once, whatever the distance (the paper's experiment).
enum class ApproachMode : std::uint8_t { kSmooth, kNone };

struct RunConfig {
  bool autostart = false;  // start when the daemon starts
  ApproachMode approach = ApproachMode::kSmooth;
  // A controlled stop (stop, SIGTERM, a finite run's end) slows the reference along its path
  // to rest within this time, then holds it there (Holding) [s].
  double stop_time_s = 0.5;
  double stop_ramp_s = 0.05;      // release: the output's ramp to 0 V [s]
  bool reload_on_change = false;  // reload when the config file is written (inotify)
  // approach none: a start whose tip [m] is farther than this from the trajectory's start is
  // refused (the reference would step by that distance at full gain).
  double max_start_offset_m = 0.005;
  // Holding's in-position window (runtime/hold_window.h): once every joint's measured error has
  // stayed within hold_window_counts encoder counts for hold_settle_s, the feedback rests (no
  // quantisation limit cycle), until an error exceeds the window by a count; 0: no window.
  // Measured on the sim (2000 counts/rev, stops after 2-5 laps): the inverse-dynamics hold
  // stands up to 2 counts off the point (its stiffness M Kp' is small against the spikes of
  // (56)), and a settle longer than a few ms lets the limit cycle run on meanwhile.
  double hold_window_counts = 2.0;  // [counts]
  double hold_settle_s = 0.002;     // [s]
};

// The approach's limits: the move's peak tip speed and acceleration (raised to the
// trajectory's own start speed and acceleration where those are higher: it must arrive with
// them).
struct ApproachConfig {
  double max_speed_mps = 0.10;   // [m/s]
  double max_accel_mps2 = 0.50;  // [m/s^2]
  double max_duration_s = 30.0;  // no slower approach than this is planned [s]
};

// hal.backend: the simulated plant (bench) or the Sensoray 626 through Comedi (rig).
enum class HalBackend : std::uint8_t { kSim, kComedi };
[[nodiscard]] constexpr const char* to_string(HalBackend b) noexcept {
  return b == HalBackend::kSim ? "sim" : "comedi";
}

struct HalConfig {
  HalBackend backend = HalBackend::kSim;
  ComediConfig comedi;
};

struct ControllerConfig {
  ControllerKind type = ControllerKind::kSyntheticVelocity;
  SyntheticVelocityGains synthetic_velocity;
  InverseDynamicsGains inverse_dynamics;
};

struct LimitsConfig {
  Vec2 u_max_V{10.0, 10.0};  // |u_i| <= u_max_i [V], within the D/A's +-10 V
  VoltagePolicy u_policy = VoltagePolicy::kSaturate;
  Vec2 q_min_deg{-180.0, 5.0};  // joint limits on the measured position [deg]
  Vec2 q_max_deg{180.0, 175.0};
  double workspace_r_min_m = 0.03;  // tip distance from the base axis [m]
  double workspace_r_max_m = 0.24;
  double det_j_min_m2 = 1.5e-3;         // |det J| floor [m^2] (0.1 l1 l2 at the paper's arm)
  double max_joint_speed_rad_s = 30.0;  // a larger step between samples is an encoder glitch
  // A reference is accepted (a trajectory, an approach) only if, sampled at T, its joint
  // accelerations stay within this and the model's inverse dynamics within feedforward_share of
  // u_max_V (the rest is the feedback's).
  double max_joint_accel_rad_s2 = 2000.0;  // [rad/s^2]
  double feedforward_share = 0.9;          // of u_max_V
  // A joint whose measured angle has not changed for longer than encoder_frozen_s and whose
  // command is |u_j| >= encoder_frozen_u_V has a frozen encoder. On the shipped circle (both
  // controllers, 2000 and 8000 counts/rev, 30 s offline) a joint sits on one count for at most
  // 34 ms, with or without |u_j| >= 0.5 V: the default time leaves a margin of 4.4.
  double encoder_frozen_s = 0.15;   // [s]
  double encoder_frozen_u_V = 0.5;  // [V]
  // While the arm is driven, a reload may change a gain of the running controller by at most
  // this factor either way (armctl reload --force may exceed it; Ready may change gains
  // freely). 4 lets a gain double or halve twice in one step and refuses a slipped decimal
  // point (x10), the usual typo.
  double max_gain_step_factor = 4.0;
};

struct TelemetryConfig {
  std::string path;    // CSV file; empty: no telemetry file
  int decimation = 1;  // write every n-th tick
  int max_mb = 1024;   // a file this large [MiB] is moved aside to path.1; 0: no limit
  int keep = 3;        // moved-aside files kept (path.1 newest ... path.<keep>)
};

// The black box: the last `seconds` of full-rate ticks, kept in memory off the loop and
// written out when a fault latches (runtime/telemetry_writer.h).
struct BlackBoxConfig {
  double seconds = 5.0;  // [s]; 0: off
  std::string dir;       // where; "": $STATE_DIRECTORY (systemd), else /tmp
};

struct SocketConfig {
  std::string path = "/run/armctl/armctl.sock";
  unsigned mode = 0660;
  std::string group;  // empty: the daemon's own group
};

struct Config {
  std::string source_path;  // the file it was read from
  std::string hash;         // FNV-1a 64 of the file's bytes, 16 hex digits
  std::string text;         // the file's bytes (the black box keeps the config in force)
  // The file whose `trajectory:` section replaced source_path's (`armctl start --trajectory`),
  // and its bytes; empty: the trajectory is source_path's own. hash then covers both files.
  std::string trajectory_source;
  std::string trajectory_text;
  LoopConfig loop;
  RunConfig run;
  HalConfig hal;
  RigParams model;
  PlantConfig plant;
  ControllerConfig controller;
  TrajectoryConfig trajectory;
  ApproachConfig approach;
  LimitsConfig limits;
  TelemetryConfig telemetry;
  BlackBoxConfig blackbox;
  SocketConfig socket;
};

struct ConfigResult {
  std::shared_ptr<const Config> config;  // null if there were errors
  std::vector<std::string> errors;       // "file:line:col: key.path: what was expected, got X"
};

// Files larger than this are refused unread [bytes] (the shipped ones are about 5 KB).
inline constexpr std::size_t kMaxConfigBytes = std::size_t{256} * 1024;

// Files larger than this are refused unread: a trajectory file (trajectory.file) [bytes].
inline constexpr std::size_t kMaxTrajectoryFileBytes = std::size_t{8} * 1024 * 1024;

struct ConfigReadOptions {
  // Asked before a file the configuration names (trajectory.file, resolved against the config
  // file's directory) is read: nullopt to read it, else why not. Unset: every file is read. A check
  // of the path, not of the file then opened: reading for someone who may read less (the
  // daemon for a client) is ReadOnBehalfOf's (config/read_as.h), not this.
  std::function<std::optional<std::string>(const std::string& path)> referenced_file_refusal;
};

// Reads and validates a whole file; never throws.
[[nodiscard]] ConfigResult load_config(const std::string& path,
                                       const ConfigReadOptions& options = {});

// A file holding only a `trajectory:` section (`armctl start --trajectory FILE`), to run in
// place of the configuration's own trajectory.
struct TrajectoryOverride {
  std::string path;  // errors name it; a trajectory.file CSV is found beside it
  std::string text;
};
// Reads path as a TrajectoryOverride (the size limit of a config file); nullopt and `error`.
[[nodiscard]] std::optional<TrajectoryOverride> read_trajectory_override(const std::string& path,
                                                                         std::string& error);

// What a valid file still needs of the host it runs on (socket.group exists). armctld checks
// it at start and in --check-config; the file itself stays valid anywhere (tests, packaging).
[[nodiscard]] std::vector<std::string> check_on_this_host(const Config& c);
// The same from text already read; `name` is used in the messages.
[[nodiscard]] ConfigResult parse_config(const std::string& text, const std::string& name,
                                        const ConfigReadOptions& options = {});
// The same with the trajectory section taken from `trajectory` (null: the file's own): the whole
// is validated as one configuration (the feasibility checks use this file's model and limits).
[[nodiscard]] ConfigResult parse_config(const std::string& text, const std::string& name,
                                        const ConfigReadOptions& options,
                                        const TrajectoryOverride* trajectory);
[[nodiscard]] ConfigResult load_config(const std::string& path, const ConfigReadOptions& options,
                                       const TrajectoryOverride* trajectory);

[[nodiscard]] std::string fnv1a_hex(const std::string& bytes);

}  // namespace armctl
