# armctl realistic bench: config/sim.yaml (the paper's rig, Section 4, on the simulated plant)
# with the effects a rig of its kind has and the model (43)-(48) lacks (plant.unmodeled). The
# values are what such hardware plausibly has, each with its reason; they are not fitted to the
# paper's experiment. docs/bench.md gives what this preset does to both controllers.
# Every key is documented in README.md ("Configuration reference"). Units are in the key names.

loop:
  period_s: 0.001        # T: 1 kHz sampling, as on the rig [s]            (restart-only)
  priority: 80           # SCHED_FIFO priority of the loop thread          (restart-only)
  cpu: auto              # auto: the last CPU allowed (none on one CPU); N: that CPU; -1: not pinned (restart-only)
  realtime: warn         # enforce: a failed real-time set-up step is fatal; warn: log and go on
  overrun_limit: 3       # this many consecutive missed deadlines is a fault
  stall_limit_ms: 20     # a wake-up this late after its deadline is a fault (loop stopped) [ms]

run:
  autostart: true        # bench: start tracking as soon as the daemon is up
  approach: none         # none: the trajectory from t = 0 at once (the paper's experiment);
                         # smooth: a minimum-jerk move onto its start (approach:)
  stop_time_s: 0.5       # stop: slow to rest along the path within this time, then hold [s]
  stop_ramp_s: 0.05      # release: ramp the output to 0 V over this time [s]
  max_start_offset_m: 0.17  # approach none: refuse a start with the tip farther than this from
                         # the trajectory's start [m]; the paper's q(0) is 160 mm from the
                         # circle's, closed by the bounded secondary loop tanh (17)
  hold_window_counts: 1  # Holding: the feedback rests within this many counts of the point
                         # (the synthetic-velocity hold settles within one) [counts]
  reload_on_change: false  # true: reload when this file is written (inotify); else SIGHUP or armctl reload

hal:
  backend: sim           # sim | comedi                                    (restart-only)

model:                   # what the controllers believe: Section 4.1 and Table 1
  l1_m: 0.115
  l2_m: 0.130
  # theta_1..theta_6 [kg m V/N], theta_7..8 [V s/rad], theta_9..12 [V]
  theta: [0.0480, 0.0037, 0.0033, 0.0161, 0.0220, 0.0162,
          0.0070, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]

plant:                   # the simulated arm (sim backend only)
  # theta: [...]         # the plant's own Table 1 for model-mismatch studies; default: model.theta
  q0_deg: [45, 90]       # initial posture q(0) (Section 4.2) [deg]
  substeps: 10           # RK4 steps per sample (0.1 ms)
  counts_per_rev: 2000   # 2000: the stock s626 driver counts x1; 8000: x4; 0: exact positions
  encoder_phase: [0.5, 0.5]  # where the first edge lies, in counts; 0.5 = rounding
  noise_std_rad: 0.0     # Gaussian noise on q before quantisation [rad]
  noise_seed: 1
  faults: []             # injected faults (sim only), e.g. [{kind: encoder_freeze, at_s: 2.0, joint: 1}]
  unmodeled:             # what a rig of the paper's kind has and the model lacks (docs/bench.md)
    # Brush DC motors and their bearings break away at some 20-40 % above the sliding (Coulomb)
    # level; theta_9 and theta_11 are about 0.056 V, so 0.02 V on each joint is ~35 % more.
    static_friction_V: [0.02, 0.02]
    # Boundary lubrication gives way to the Coulomb level within a few hundredths of a rad/s
    # for motor bearings and brushes (Armstrong-Helouvry's survey: 1e-3..1e-1 in such units).
    stribeck_velocity_rad_s: [0.02, 0.02]
    # A 7-slot armature in a 4-pole field cogs LCM(7, 4) = 28 times a revolution; a skewed
    # armature keeps it to about 1 % of the continuous torque (some 3 V of the 10 V range).
    cogging_V: [0.03, 0.02]
    cogging_cycles_per_rev: [28, 28]
    # Analog brush servo amplifiers in current mode close their current loop at 2-3 kHz.
    amplifier_bandwidth_hz: [2500, 2500]
    # The Sensoray 626's D/A converters are 14-bit over +-10 V: 1.2 mV a step.
    dac_bits: 14
    # The loop writes its output within its own period, some tens of microseconds after the
    # read: no whole period of transport delay.
    output_delay_ticks: 0

controller:
  type: synthetic-velocity   # synthetic-velocity (57)-(58) | inverse-dynamics (55)-(56)
  synthetic_velocity:        # Section 4.4
    Kp: [0.8, 0.8]           # Kp' [V s/rad]
    Ki: [8.0, 8.0]           # Ki' [V/rad]
    A: [500.0, 500.0]        # filter (15)-(16) [1/s]; needs 0 < A T < 2
    Ko: [8.0, 6.0]           # secondary loop (17) [1/s]
  inverse_dynamics:          # Section 4.3
    Kp: [100.0, 100.0]       # Kp' [1/s^2]
    Kv: [20.0, 20.0]         # Kv' [1/s]

trajectory:                  # the circle (49)
  centre_m: [0.1061, 0.1061]
  radius_m: 0.05
  speed_mps: 0.30

limits:
  u_max_V: [10.0, 10.0]      # per-joint command limit, within the D/A's +-10 V
  u_policy: saturate         # saturate | fault when the command exceeds u_max_V
  q_min_deg: [-180, 5]       # joint limits on the measured angles [deg]
  q_max_deg: [180, 175]
  workspace_r_min_m: 0.03    # tip distance from the base axis [m]
  workspace_r_max_m: 0.24
  det_j_min_m2: 0.0015       # |det J| = l1 l2 |sin q2| floor [m^2]
  max_joint_speed_rad_s: 30  # a larger step between two samples is an encoder glitch
  encoder_frozen_s: 0.15    # a joint whose count stays put longer than this [s] ...
  encoder_frozen_u_V: 0.5   # ... with |u_j| >= this [V] has a frozen encoder

telemetry:
  path: ""                   # CSV file written by the daemon; "" = none (or --telemetry)
  decimation: 1              # write every n-th tick
  max_mb: 1024               # at this size [MiB] the file moves to path.1 and a new one starts; 0 = no limit
  keep: 3                    # moved-aside files kept: path.1 (newest) ... path.3; a restart moves one too

blackbox:                    # on a fault: the last seconds of full-rate ticks as a telemetry CSV
  seconds: 5                 # kept in memory off the loop; 0 = off (restart-only)
  dir: ""                    # "" = /tmp (or $STATE_DIRECTORY under systemd)

socket:
  path: /tmp/armctl-sim.sock # control socket (armctl talks to it)           (restart-only)
  mode: "0660"
  group: ""                  # "" = the daemon's own group
