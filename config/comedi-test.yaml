# armctl on the comedi_test kernel driver (scripts/qemu-comedi-test): the paper's rig with the
# D/As on AO 0/1 and the "encoders" on AI 2/3, which comedi_test loops back from AO 2/3, where
# armctl-plant-emulator writes the simulated arm's counts. Same controller, trajectory and
# limits as sim.yaml; only the HAL (and loop.realtime: warn) differ.
# Every key is documented in README.md ("Configuration reference"). Units are in the key names.

loop:
  period_s: 0.001        # T: 1 kHz sampling [s]
  priority: 80           # SCHED_FIFO priority of the loop thread
  cpu: -1
  realtime: warn         # the VM may refuse some real-time steps; timing is not under test there
  overrun_limit: 3       # under QEMU -icount the guest's clock is steady (scripts/qemu-comedi-test)
  stall_limit_ms: 20     # a wake-up this late after its deadline is a fault (loop stopped) [ms]

run:
  autostart: true        # start tracking as soon as the daemon is up
  approach: none         # none: the trajectory from t = 0 at once (the paper's experiment);
                         # smooth: a minimum-jerk move onto its start (approach:)
  stop_time_s: 0.5       # stop: slow to rest along the path within this time, then hold [s]
  stop_ramp_s: 0.05      # release: ramp the output to 0 V over this time [s]
  max_start_offset_m: 0.17  # approach none: refuse a start with the tip farther than this from
                         # the trajectory's start [m]; the paper's q(0) is 160 mm from the
                         # circle's, closed by the bounded secondary loop tanh (17)

hal:
  backend: comedi
  comedi:
    device: /dev/comedi0
    board: generic       # comedi_test: 16-bit codes, 0 V = comedi_from_phys(0) = 32768
    encoders:            # AI subdevice 0: channel k reads back AO channel k (comedi_test)
      # 16-bit codes unwrapped modulo 2^16, through the same code as the s626's 24-bit
      # counters; joint 2 counts the other way (sign -1) to exercise the sign handling.
      - {subdevice: 0, channel: 2, sign: 1, counts_per_rev: 2000, q0_deg: 45}
      - {subdevice: 0, channel: 3, sign: -1, counts_per_rev: 2000, q0_deg: 90}
    dacs:                # AO subdevice 1, range 0 = +-10 V
      - {subdevice: 1, channel: 0, range: 0, sign: 1}
      - {subdevice: 1, channel: 1, range: 0, sign: -1, limit_V: 10}

model:                   # what the controllers believe: Section 4.1 and Table 1
  l1_m: 0.115
  l2_m: 0.130
  theta: [0.0480, 0.0037, 0.0033, 0.0161, 0.0220, 0.0162,
          0.0070, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]

plant:                   # the arm armctl-plant-emulator simulates behind the device
  q0_deg: [45, 90]       # the start posture: the same as the encoders' q0_deg
  substeps: 10
  counts_per_rev: 2000
  encoder_phase: [0.5, 0.5]
  noise_std_rad: 0.0
  noise_seed: 1

controller:
  type: synthetic-velocity
  synthetic_velocity:
    Kp: [0.8, 0.8]
    Ki: [8.0, 8.0]
    A: [500.0, 500.0]
    Ko: [8.0, 6.0]
  inverse_dynamics:
    Kp: [100.0, 100.0]
    Kv: [20.0, 20.0]

trajectory:
  centre_m: [0.1061, 0.1061]
  radius_m: 0.05
  speed_mps: 0.30

limits:
  u_max_V: [10.0, 10.0]
  u_policy: saturate
  q_min_deg: [-180, 5]
  q_max_deg: [180, 175]
  workspace_r_min_m: 0.03
  workspace_r_max_m: 0.24
  det_j_min_m2: 0.0015
  max_joint_speed_rad_s: 30
  encoder_frozen_s: 0.15    # a joint whose count stays put longer than this [s] ...
  encoder_frozen_u_V: 0.5   # ... with |u_j| >= this [V] has a frozen encoder

telemetry:
  path: ""
  decimation: 1

socket:
  path: /tmp/armctl-comedi-test.sock
  mode: "0660"
  group: ""
