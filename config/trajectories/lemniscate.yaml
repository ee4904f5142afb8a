# A figure-eight of 8 x 4 cm, a lap every 4 s, three laps: armctl start --trajectory FILE.
# A trajectory file holds one section, trajectory:, as in a configuration file (README,
# "Trajectories"); it runs with the model, gains and limits of the configuration in force.
trajectory:
  kind: lemniscate
  lemniscate: {centre_m: [0.11, 0.11], width_m: 0.08, height_m: 0.04, period_s: 4.0}
  laps: 3
