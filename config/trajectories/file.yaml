# An ellipse (centre [0.12, 0.10] m, semi-axes 0.04 and 0.025 m) once round in 8 s, from rest
# to rest (its phase follows the minimum-jerk profile 10 s^3 - 15 s^4 + 6 s^5 of s = t / 8 s),
# as rows t,x,y every 10 ms in ellipse.csv beside this file; the derivatives come from the
# file's spline.
trajectory:
  kind: file
  file: ellipse.csv
