# A C2 cubic spline through the same points at 0.1 m/s, at rest at both ends.
trajectory:
  kind: waypoints
  waypoints:
    points_m: [[0.12, 0.14], [0.15, 0.05], [0.10, 0.15], [0.05, 0.12], [0.12, 0.14]]
    mode: spline
    speed_mps: 0.10
