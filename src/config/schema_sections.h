// The keys of every section of the configuration, one Schema<S>::visit for each section S
// (the vocabulary: config/schema_vocabulary.h). The order of the visits is the order of the
// README's table and of the reload's report of changed keys.
#pragma once

#include <cmath>
#include <span>

#include "config/config.h"
#include "config/schema_vocabulary.h"

namespace armctl {

template <>
struct Schema<LoopConfig> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = LoopConfig;
    v.real(&S::period_s, {"period_s", "a period in [1e-5, 0.1] s", "s", Reload::kRestart},
           [](double x) { return x >= 1e-5 && x <= 0.1; });
    v.integer(&S::priority,
              {"priority", "a SCHED_FIFO priority 1..99", "SCHED_FIFO", Reload::kRestart},
              [](long long x) { return x >= 1 && x <= 99; });
    v.custom(&S::cpu,
             {"cpu",
              "auto, a CPU index, or -1 for no pinning (every other thread runs on the allowed "
              "CPUs minus this one)",
              "CPU index", Reload::kRestart, "", "auto (the last allowed CPU; none on one CPU)"},
             Custom::kLoopCpu);
    v.choice(&S::realtime, {"realtime", nullptr, "", Reload::kRestart},
             std::span<const Word<RealtimePolicy>>(kRealtimeWords));
    v.integer(&S::overrun_limit, {"overrun_limit", "an integer 1..1000", "ticks", Reload::kRestart},
              [](long long x) { return x >= 1 && x <= 1000; });
    v.real(&S::stall_limit_ms,
           {"stall_limit_ms", "a duration in [1, 10000] ms", "ms", Reload::kRestart},
           [](double x) { return x >= 1.0 && x <= 10000.0; });
  }
};

template <>
struct Schema<RunConfig> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = RunConfig;
    v.boolean(&S::autostart,
              {"autostart", "true or false", "", Reload::kLive, "read at start only"});
    v.choice(&S::approach, {"approach", nullptr, "", Reload::kLive, "taken by the next start"},
             std::span<const Word<ApproachMode>>(kApproachWords));
    v.real(&S::stop_time_s,
           {"stop_time_s", "a duration in [0.01, 10] s (controlled stop to rest, then Holding)",
            "s", Reload::kLive},
           [](double x) { return x >= 0.01 && x <= 10.0; });
    v.real(&S::stop_ramp_s,
           {"stop_ramp_s", "a duration in [0, 5] s (release: ramp to 0 V)", "s", Reload::kLive},
           [](double x) { return x >= 0.0 && x <= 5.0; });
    v.boolean(&S::reload_on_change,
              {"reload_on_change", "true or false (reload when the file is written, inotify)", "",
               Reload::kRestart});
    v.real(&S::max_start_offset_m,
           {"max_start_offset_m",
            "a distance in [0, 1] m (approach none: a start farther from the trajectory's start "
            "is refused)",
            "m", Reload::kLive},
           [](double x) { return x >= 0.0 && x <= 1.0; });
    v.real(&S::hold_window_counts,
           {"hold_window_counts",
            "0 (no window) or a count in [0.5, 10] (Holding: the feedback rests once every "
            "joint's measured error stays within it, until one exceeds it by a count)",
            "counts", Reload::kLive},
           [](double x) { return x == 0.0 || (x >= 0.5 && x <= 10.0); });
    v.real(&S::hold_settle_s,
           {"hold_settle_s",
            "a duration in [0, 1] s (the error within hold_window_counts this long before the "
            "feedback rests)",
            "s", Reload::kLive},
           [](double x) { return x >= 0.0 && x <= 1.0; });
  }
};

template <>
struct Schema<ApproachConfig> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = ApproachConfig;
    v.real(&S::max_speed_mps, {"max_speed_mps", "a positive speed [m/s]", "m/s", Reload::kLive},
           schema_rules::positive);
    v.real(&S::max_accel_mps2,
           {"max_accel_mps2", "a positive acceleration [m/s^2]", "m/s^2", Reload::kLive},
           schema_rules::positive);
    v.real(&S::max_duration_s, {"max_duration_s", "a duration in [0.1, 600] s", "s", Reload::kLive},
           [](double x) { return x >= 0.1 && x <= 600.0; });
  }
};

template <>
struct Schema<HalConfig> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = HalConfig;
    v.choice(&S::backend, {"backend", nullptr, "", Reload::kRestart},
             std::span<const Word<HalBackend>>(kHalBackendWords));
    v.custom(&S::comedi,
             {"comedi",
              "device, board (s626 | generic), encoders, dacs, enable, heartbeat (toggled every "
              "live tick, for an external watchdog): see docs/rig.md",
              "", Reload::kRestart, "", "s626 on /dev/comedi0"},
             Custom::kComedi);
  }
};

inline constexpr const char* kThetaAccepts =
    "positive numbers (Table 1, theta_1..12), M-bar (44) positive definite at every q2";

template <>
struct Schema<RigParams> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = RigParams;
    v.real(&S::l1_m, {"l1_m", "a positive length [m]", "m", Reload::kReady},
           schema_rules::positive);
    v.real(&S::l2_m, {"l2_m", "a positive length [m]", "m", Reload::kReady},
           schema_rules::positive);
    // Positive, and M-bar (44) positive definite: checked whole, each parameter named
    // (config/theta_checks.h), so the rule here takes any finite number.
    v.real(&S::theta, {"theta", kThetaAccepts, "Table 1 units", Reload::kReady, "", "Table 1"},
           schema_rules::any);
  }
};

// plant.unmodeled (hal/sim/unmodeled.h, docs/bench.md): each effect off at 0.
template <>
struct Schema<UnmodeledConfig> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = UnmodeledConfig;
    // The excess of the breakaway torque over the Coulomb terms theta_9..12 of (47).
    v.real(&S::static_friction_V,
           {"static_friction_V",
            "numbers >= 0 [V] (breakaway friction above theta_9..12, Karnopp stick/slip)", "V",
            Reload::kRestart},
           schema_rules::non_negative);
    // > 0 where static_friction_V > 0: checked across keys (config_checks.cpp).
    v.real(&S::stribeck_velocity_rad_s,
           {"stribeck_velocity_rad_s",
            "numbers >= 0 [rad/s] (> 0 where static_friction_V > 0: the Stribeck curve's width)",
            "rad/s", Reload::kRestart},
           schema_rules::non_negative);
    v.real(&S::cogging_V,
           {"cogging_V", "numbers >= 0 [V] (the ripple c sin(n q) against the drive)", "V",
            Reload::kRestart},
           schema_rules::non_negative);
    v.real(&S::cogging_cycles_per_rev,
           {"cogging_cycles_per_rev", "whole numbers 0..1000 (n of the ripple)", "1/rev",
            Reload::kRestart},
           [](double x) { return x >= 0.0 && x <= 1000.0 && x == std::floor(x); });
    // The lag is solved exactly over each substep (its input is held), so any bandwidth is
    // stable; the bound keeps it within what an amplifier's current loop is (a few kHz).
    v.real(&S::amplifier_bandwidth_hz,
           {"amplifier_bandwidth_hz", "frequencies in [0, 10000] Hz (0: ideal amplifier)", "Hz",
            Reload::kRestart},
           [](double x) { return x >= 0.0 && x <= kMaxAmplifierBandwidthHz; });
    v.integer(&S::dac_bits,
              {"dac_bits", "0 (ideal) or a resolution 8..24 bits over +-10 V (the s626: 14)",
               "bits", Reload::kRestart},
              [](long long x) { return x == 0 || (x >= kMinDacBits && x <= kMaxDacBits); });
    v.integer(&S::output_delay_ticks,
              {"output_delay_ticks", "an integer 0..100 (the output's transport delay)", "periods",
               Reload::kRestart},
              [](long long x) { return x >= 0 && x <= kMaxOutputDelayTicks; });
  }
};

template <>
struct Schema<PlantConfig> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = PlantConfig;
    v.real(&S::theta,
           {"theta", kThetaAccepts, "Table 1 units", Reload::kRestart, "", "model.theta"},
           schema_rules::any);  // checked whole, as model.theta is
    v.real(&S::q0_deg, {"q0_deg", "numbers [deg]", "deg", Reload::kRestart}, schema_rules::any);
    v.integer(&S::substeps, {"substeps", "an integer 1..1000", "RK4 steps", Reload::kRestart},
              [](long long x) { return x >= 1 && x <= 1000; });
    v.integer(
        &S::counts_per_rev,
        {"counts_per_rev", "a count 0..16777216 (0: exact positions)", "counts", Reload::kRestart},
        [](long long x) { return x >= 0 && x <= 1 << 24; });
    v.real(&S::encoder_phase, {"encoder_phase", "phases in [0, 1)", "counts", Reload::kRestart},
           [](double x) { return x >= 0.0 && x < 1.0; });
    v.real(&S::noise_std_rad,
           {"noise_std_rad", "a non-negative number [rad]", "rad", Reload::kRestart},
           schema_rules::non_negative);
    v.integer(&S::noise_seed, {"noise_seed", "a non-negative integer", "", Reload::kRestart},
              [](long long x) { return x >= 0 && x < (1ll << 31); });
    v.custom(&S::faults,
             {"faults",
              "a list (at most 8) of injected faults, sim backend only: see the README's "
              "fault injection",
              "", Reload::kRestart, "", "[]"},
             Custom::kFaults);
    v.section(&S::unmodeled, "unmodeled");
  }
};

template <>
struct Schema<SyntheticVelocityGains> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = SyntheticVelocityGains;
    // The ranges are the arm's (the D/A's 10 V on 0.1 rad/s of velocity error, 1 mrad of its
    // integral, 1 mm of tip error at 1 m/s); stability at T is checked across keys
    // (gain_stability.h).
    v.real(&S::kp, {"Kp", "positive numbers up to 100 [V s/rad]", "V s/rad", Reload::kLive},
           [](double x) { return x > 0.0 && x <= 100.0; });
    v.real(&S::ki,
           {"Ki", "positive numbers up to 10000 [V/rad]", "V/rad", Reload::kLive, "xi rescaled"},
           [](double x) { return x > 0.0 && x <= 1e4; });
    v.custom(&S::a, {"A", "numbers a with 0 < a T < 2", "1/s", Reload::kLive, "x rescaled"},
             Custom::kFilterPole);
    v.real(&S::ko, {"Ko", "positive numbers up to 1000 [1/s]", "1/s", Reload::kLive},
           [](double x) { return x > 0.0 && x <= 1e3; });
  }
};

template <>
struct Schema<InverseDynamicsGains> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = InverseDynamicsGains;
    // A closed-loop bandwidth up to 1000 rad/s; stability at T: gain_stability.h.
    v.real(&S::kp, {"Kp", "positive numbers up to 1e6 [1/s^2]", "1/s^2", Reload::kLive},
           [](double x) { return x > 0.0 && x <= 1e6; });
    v.real(&S::kv, {"Kv", "positive numbers up to 2000 [1/s]", "1/s", Reload::kLive},
           [](double x) { return x > 0.0 && x <= 2000.0; });
  }
};

template <>
struct Schema<ControllerConfig> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = ControllerConfig;
    v.choice(&S::type, {"type", nullptr, "", Reload::kReady},
             std::span<const Word<ControllerKind>>(kControllerWords));
    v.section(&S::synthetic_velocity, gain_section(ControllerKind::kSyntheticVelocity));
    v.section(&S::inverse_dynamics, gain_section(ControllerKind::kInverseDynamics));
  }
};

template <>
struct Schema<LemniscateParams> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = LemniscateParams;
    v.real(&S::centre_m, {"centre_m", "numbers [m]", "m", Reload::kHeld}, schema_rules::any);
    v.real(&S::width_m, {"width_m", "a positive length [m]", "m", Reload::kHeld},
           schema_rules::positive);
    v.real(&S::height_m, {"height_m", "a positive length [m]", "m", Reload::kHeld},
           schema_rules::positive);
    v.real(&S::period_s, {"period_s", "a positive duration [s]", "s", Reload::kHeld},
           schema_rules::positive);
  }
};

template <>
struct Schema<WaypointsParams> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = WaypointsParams;
    v.custom(
        &S::points_m,
        {"points_m", "a list of 2..1000 points [x, y] in metres", "m", Reload::kHeld, "", "[]"},
        Custom::kWaypoints);
    v.choice(&S::mode, {"mode", nullptr, "", Reload::kHeld},
             std::span<const Word<WaypointMode>>(kWaypointModeWords));
    v.real(&S::max_speed_mps,
           {"max_speed_mps", "a positive speed [m/s] (minimum_jerk)", "m/s", Reload::kHeld},
           schema_rules::positive);
    v.real(&S::max_accel_mps2,
           {"max_accel_mps2", "a positive acceleration [m/s^2] (minimum_jerk)", "m/s^2",
            Reload::kHeld},
           schema_rules::positive);
    v.real(&S::speed_mps, {"speed_mps", "a positive speed [m/s] (spline)", "m/s", Reload::kHeld},
           schema_rules::positive);
    v.real(&S::dwell_s, {"dwell_s", "a duration in [0, 600] s", "s", Reload::kHeld},
           [](double x) { return x >= 0.0 && x <= 600.0; });
  }
};

template <>
struct Schema<TrajectoryConfig> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = TrajectoryConfig;
    v.choice(&S::kind, {"kind", nullptr, "", Reload::kHeld},
             std::span<const Word<TrajectoryKind>>(kTrajectoryKindWords));
    v.real(&S::centre_m, {"centre_m", "numbers [m] (circle)", "m", Reload::kHeld},
           schema_rules::any);
    v.real(&S::radius_m, {"radius_m", "a positive radius [m] (circle)", "m", Reload::kHeld},
           schema_rules::positive);
    v.real(&S::speed_mps, {"speed_mps", "a positive speed [m/s] (circle)", "m/s", Reload::kHeld},
           schema_rules::positive);
    v.integer(
        &S::laps,
        {"laps", "an integer 0..1000000 (periodic kinds; 0: endless)", "periods", Reload::kHeld},
        [](long long x) { return x >= 0 && x <= 1000000; });
    v.real(&S::duration_s,
           {"duration_s", "a duration in [0, 1e6] s (0: the kind's own; a finite run)", "s",
            Reload::kHeld},
           [](double x) { return x >= 0.0 && x <= 1e6; });
    v.section(&S::lemniscate, "lemniscate");
    v.section(&S::waypoints, "waypoints");
    v.custom(&S::file,
             {"file",
              "a CSV path (relative to the config file) of t,x,y or t,x,y,xd,yd,xdd,ydd rows [s, "
              "m]",
              "", Reload::kHeld, "", "\"\""},
             Custom::kTrajectoryFile);
    v.custom(&S::joint_fourier,
             {"joint_fourier",
              "base_hz, offset_deg [q1, q2], sin_deg and cos_deg: per joint a list of at most 16 "
              "coefficients [deg]",
              "", Reload::kHeld, "", "none"},
             Custom::kJointFourier);
  }
};

template <>
struct Schema<LimitsConfig> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = LimitsConfig;
    v.real(&S::u_max_V,
           {"u_max_V", "voltages in (0, 10] (the D/A range is +-10 V)", "V", Reload::kLive},
           [](double x) { return x > 0.0 && x <= 10.0; });
    v.choice(&S::u_policy, {"u_policy", nullptr, "", Reload::kLive},
             std::span<const Word<VoltagePolicy>>(kVoltagePolicyWords));
    v.real(&S::q_min_deg, {"q_min_deg", "numbers [deg]", "deg", Reload::kLive}, schema_rules::any);
    v.real(&S::q_max_deg, {"q_max_deg", "numbers [deg]", "deg", Reload::kLive}, schema_rules::any);
    v.real(&S::workspace_r_min_m, {"workspace_r_min_m", "a distance >= 0 [m]", "m", Reload::kLive},
           schema_rules::non_negative);
    v.real(&S::workspace_r_max_m, {"workspace_r_max_m", "a distance > 0 [m]", "m", Reload::kLive},
           schema_rules::positive);
    v.real(&S::det_j_min_m2, {"det_j_min_m2", "a positive number [m^2]", "m^2", Reload::kLive},
           schema_rules::positive);
    v.real(&S::max_joint_speed_rad_s,
           {"max_joint_speed_rad_s", "a positive speed [rad/s]", "rad/s", Reload::kLive},
           schema_rules::positive);
    v.real(
        &S::max_joint_accel_rad_s2,
        {"max_joint_accel_rad_s2", "a positive acceleration [rad/s^2]", "rad/s^2", Reload::kLive},
        schema_rules::positive);
    v.real(&S::feedforward_share,
           {"feedforward_share", "a fraction in (0, 1] of u_max_V", "", Reload::kLive},
           [](double x) { return x > 0.0 && x <= 1.0; });
    v.real(&S::encoder_frozen_s,
           {"encoder_frozen_s", "a duration in (0, 60] s", "s", Reload::kLive},
           [](double x) { return x > 0.0 && x <= 60.0; });
    v.real(&S::encoder_frozen_u_V,
           {"encoder_frozen_u_V", "a voltage in (0, 10] V", "V", Reload::kLive},
           [](double x) { return x > 0.0 && x <= 10.0; });
    v.real(&S::max_gain_step_factor,
           {"max_gain_step_factor",
            "a factor in [1, 1e6] (a live gain change while the arm is driven, either way)", "",
            Reload::kLive, "the running one applies"},
           [](double x) { return x >= 1.0 && x <= 1e6; });
  }
};

template <>
struct Schema<TelemetryConfig> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = TelemetryConfig;
    v.text(&S::path, {"path", "a file path (\"\": no telemetry file)", "", Reload::kRestart});
    v.integer(&S::decimation, {"decimation", "an integer >= 1", "ticks", Reload::kRestart},
              [](long long x) { return x >= 1 && x <= 1000000; });
    v.integer(&S::max_mb,
              {"max_mb", "a size in MiB, 0..1048576 (0: no limit)", "MiB", Reload::kRestart},
              [](long long x) { return x >= 0 && x <= 1048576; });
    v.integer(&S::keep, {"keep", "a number of files, 1..100", "files", Reload::kRestart},
              [](long long x) { return x >= 1 && x <= 100; });
  }
};

template <>
struct Schema<BlackBoxConfig> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = BlackBoxConfig;
    v.real(&S::seconds, {"seconds", "a duration in [0, 60] s (0: off)", "s", Reload::kRestart},
           [](double x) { return x >= 0.0 && x <= 60.0; });
    v.text(&S::dir, {"dir", "a directory (\"\": $STATE_DIRECTORY under systemd, else /tmp)", "",
                     Reload::kRestart});
  }
};

template <>
struct Schema<SocketConfig> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = SocketConfig;
    v.text(&S::path,
           {"path", "a socket path of 1..107 characters without NUL bytes", "", Reload::kRestart});
    v.custom(&S::mode,
             {"mode", "an octal file mode like \"0660\"", "", Reload::kRestart, "", "\"0660\""},
             Custom::kSocketMode);
    v.text(&S::group,
           {"group",
            "a group that exists on this host (--check-config checks; \"\": the daemon's own)", "",
            Reload::kRestart});
  }
};

// The file's sections, in the order they are read (a later one may depend on an earlier one:
// plant.theta defaults to model.theta, A's bound to loop.period_s).
template <>
struct Schema<Config> {
  template <class V>
  static constexpr void visit(V& v) {
    using S = Config;
    v.section(&S::loop, "loop");
    v.section(&S::run, "run");
    v.section(&S::hal, "hal");
    v.section(&S::model, "model");
    v.section(&S::plant, "plant");
    v.section(&S::controller, "controller");
    v.section(&S::trajectory, "trajectory");
    v.section(&S::approach, "approach");
    v.section(&S::limits, "limits");
    v.section(&S::telemetry, "telemetry");
    v.section(&S::blackbox, "blackbox");
    v.section(&S::socket, "socket");
  }
};

}  // namespace armctl
