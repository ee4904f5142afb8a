# Rest-to-rest minimum-jerk moves through four points and back, 0.5 s at each.
trajectory:
  kind: waypoints
  waypoints:
    points_m: [[0.12, 0.14], [0.15, 0.05], [0.10, 0.15], [0.05, 0.12], [0.12, 0.14]]
    mode: minimum_jerk
    max_speed_mps: 0.10
    max_accel_mps2: 0.50
    dwell_s: 0.5
