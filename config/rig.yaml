# armctl rig configuration: the paper's rig (Section 4) on a Sensoray 626 through Comedi.
# Every key is documented in README.md ("Configuration reference"). Units are in the key names.

loop:
  period_s: 0.001        # T: 1 kHz sampling, as on the rig [s]            (restart-only)
  priority: 80           # SCHED_FIFO priority of the loop thread          (restart-only)
  cpu: auto              # auto: the last CPU allowed (none on one CPU); N: that CPU; -1: not pinned (restart-only)
  realtime: enforce      # enforce: a failed real-time set-up step is fatal; warn: log and go on
  overrun_limit: 3       # this many consecutive missed deadlines is a fault
  stall_limit_ms: 20     # a wake-up this late after its deadline is a fault (loop stopped) [ms]

run:
  autostart: false       # rig: the service never starts motion by itself; `armctl start` does
  approach: smooth       # start: a minimum-jerk move from where the tip rests onto the
                         # trajectory's start (limits below), then the trajectory
  stop_time_s: 0.5       # stop: slow to rest along the path within this time, then hold [s]
  stop_ramp_s: 0.05      # release: ramp the output to 0 V over this time [s]
  reload_on_change: false  # true: reload when this file is written (inotify); else SIGHUP or armctl reload

hal:
  backend: comedi        # sim | comedi                                    (restart-only)
  comedi:
    device: /dev/comedi0
    board: s626          # s626: counter set-up of the stock driver, exact 0 V code; generic
    encoders:            # counter subdevice 5, channels 0 and 1 (4 and 5 are the driver's)
      - {subdevice: 5, channel: 0, sign: 1, counts_per_rev: 2000}
      - {subdevice: 5, channel: 1, sign: 1, counts_per_rev: 2000}
    dacs:                # AO subdevice 1, range 0 = +-10 V
      - {subdevice: 1, channel: 0, range: 0, sign: 1}
      - {subdevice: 1, channel: 1, range: 0, sign: 1}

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
  kind: circle               # circle | lemniscate | waypoints | file | joint_fourier
  centre_m: [0.1061, 0.1061]
  radius_m: 0.05
  speed_mps: 0.30
  laps: 5                    # a finite run: five laps, then the controlled stop and Holding

approach:                    # the move onto the trajectory's start at `start`
  max_speed_mps: 0.10        # peak tip speed [m/s] (raised to the trajectory's start speed)
  max_accel_mps2: 0.50       # peak tip acceleration [m/s^2] (likewise)
  max_duration_s: 30.0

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
  path: /var/lib/armctl/telemetry.csv  # CSV written by the daemon; "" = none
  decimation: 1              # write every n-th tick
  max_mb: 1024               # at this size [MiB] the file moves to path.1 and a new one starts; 0 = no limit
  keep: 3                    # moved-aside files kept: path.1 (newest) ... path.3; a restart moves one too

blackbox:                    # on a fault: the last seconds of full-rate ticks as a telemetry CSV
  seconds: 5                 # kept in memory off the loop; 0 = off (restart-only)
  dir: ""                    # "" = $STATE_DIRECTORY: /var/lib/armctl under the service

socket:
  path: /run/armctl/armctl.sock  # control socket (armctl talks to it)       (restart-only)
  mode: "0660"
  group: armctl              # members of this group may use armctl
