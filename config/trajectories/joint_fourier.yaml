# An excitation trajectory for identification: two harmonics of 0.2 Hz per joint about the
# start posture [45, 90] deg, tracked in operational space through h(q); five periods.
trajectory:
  kind: joint_fourier
  joint_fourier:
    base_hz: 0.2
    offset_deg: [45, 90]
    sin_deg: [[10, 4], [8, 3]]
    cos_deg: [[0, 2], [5]]
  duration_s: 25
