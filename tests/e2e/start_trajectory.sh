#!/usr/bin/env bash
# End-to-end `armctl start --trajectory FILE` on the sim daemon, as a lab would run its own
# experiment on the rig configuration: the example files of config/trajectories/ are validated
# against the configuration in force, run after a smooth approach, kept across a gain reload,
# refused with the file's line when infeasible (nothing changes, the arm keeps holding), never
# read for a client that could not read them, and `--config-trajectory` goes back to the
# configuration's own circle.
#   bash start_trajectory.sh BIN_DIR SOURCE_DIR
# ctest-timeout: 900
# (for a hang only: a sanitizer build on a slow, loaded machine can approach the default 300 s)
set -euo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"
bench_config "$WORK/sim.yaml"

# The rig's way of working: up in Ready, a smooth approach at start. The socket open to all, so
# that an unprivileged client can try to make the daemon read a file for it.
overlay "$WORK/sim.yaml" "$WORK/rig.yaml" run.autostart=false run.approach=smooth 'socket.mode="0666"'
start_daemon "$WORK/rig.yaml" --telemetry "$WORK/run.csv"
[ "$(field '["trajectory"]')" = circle ] || fail "the configuration's trajectory is not the circle"

# A trajectory file is read only if the client could read it itself: a root-only file, and a
# readable trajectory file that names a root-only CSV, are refused unread.
printf 't,x,y\n0,0.1,0.1\n0.01,SECRET,0.1\n' >"$WORK/secret.csv"
chmod 600 "$WORK/secret.csv"
printf 'trajectory: {kind: file, file: secret.csv}\n' >"$WORK/names-secret.yaml"
cp "$WORK/names-secret.yaml" "$WORK/secret.yaml"
chmod 600 "$WORK/secret.yaml"
chmod 644 "$WORK/names-secret.yaml"
chmod 755 "$WORK"
cp "$BIN/armctl" "$WORK/armctl-client"
chmod 755 "$WORK/armctl-client"
for file in "$WORK/secret.yaml" "$WORK/names-secret.yaml"; do
  out=$(setpriv --reuid=nobody --regid=nogroup --clear-groups "$WORK/armctl-client" start \
    --trajectory "$file" --socket "$SOCK" 2>&1) && fail "an unprivileged start --trajectory $file moved"
  grep -q "SECRET" <<<"$out" && fail "the reply disclosed a file: $out"
  grep -q "may not read" <<<"$out" || fail "unprivileged start --trajectory $file: $out"
done
[ "$(field '["state"]')" = Ready ] || fail "a refused start moved the arm: $(field '["state"]')"
echo "ok: start --trajectory reads no file its client could not read"

# The lemniscate: validated, put in force, approached, run. The shipped file's three laps (12 s)
# can end, on a loaded machine, before the checks below that need it Running are done (under
# stress-ng beside the whole test suite), so the run is the same file with 100 laps.
overlay "$SRC/config/trajectories/lemniscate.yaml" "$WORK/lemniscate.yaml" trajectory.laps=100
LEM=$(realpath "$WORK/lemniscate.yaml")  # as the client sends it
out=$(ctl start --trajectory "$LEM") || fail "start --trajectory lemniscate.yaml: $out"
grep -q "^start: ok (trajectory lemniscate from $LEM, config [0-9a-f]\{16\})$" <<<"$out" ||
  fail "start reply: $out"
[ "$(field '["trajectory_file"]')" = "$LEM" ] || fail "status trajectory_file: $(field '["trajectory_file"]')"
wait_until 60 status_is 's["state"] == "Running" and s["t_s"] >= 0.5' ||
  fail "not 0.5 s into the lemniscate: state $(field '["state"]') ($(why))"
# Running: another start, with or without a trajectory, is refused; nothing changes.
out=$(ctl start --trajectory "$SRC/config/trajectories/spline.yaml" 2>&1) && fail "start while Running was accepted"
grep -q "cannot start in state Running" <<<"$out" || fail "start while Running: $out"
# New gains, live: the started trajectory stays (the file's own circle is not brought back).
overlay "$WORK/rig.yaml" "$WORK/gains.yaml" 'controller.synthetic_velocity.Ki=[9.0, 9.0]'
out=$(ctl reload "$WORK/gains.yaml") || fail "gain reload while running the lemniscate: $out"
[ "$(field '["trajectory"]')" = lemniscate ] || fail "a reload replaced the started trajectory"
[ "$(field '["gains"]["Ki"]')" = "[9.0, 9.0]" ] || fail "the reload's gains: $(field '["gains"]')"
echo "ok: the lemniscate from its own file runs, and stays across a gain reload"

ctl stop >/dev/null || fail "armctl stop failed"
wait_until 30 status_is 's["state"] == "Holding"' || fail "the stop did not end in Holding ($(why))"
hash=$(field '["config_hash"]')
# Holding: an infeasible file is refused naming its line, the limit and the value; nothing
# changes and the arm keeps holding.
printf '# too fast\ntrajectory:\n  kind: lemniscate\n  lemniscate: {centre_m: [0.11, 0.11], width_m: 0.08, height_m: 0.04, period_s: 0.1}\n' \
  >"$WORK/fast.yaml"
out=$(ctl start --trajectory "$WORK/fast.yaml" 2>&1) && fail "an infeasible trajectory was started"
grep -qE "^armctl start: $WORK/fast.yaml:3:3: trajectory: at t = 0.000 s joint 2 speed 37.7 rad/s exceeds limits.max_joint_speed_rad_s = 30 rad/s( \(worst [0-9.]+ rad/s at t = [0-9.]+ s\))?$" <<<"$out" ||
  fail "infeasible start --trajectory: $out"
[ "$(field '["config_hash"]')" = "$hash" ] || fail "a refused trajectory changed the configuration"
[ "$(field '["state"]')" = Holding ] || fail "a refused trajectory left Holding: $(field '["state"]')"
echo "ok: an infeasible trajectory file is refused at its line; the arm keeps holding"

# Back to the configuration's own circle, approached from where the arm holds.
out=$(ctl start --config-trajectory) || fail "start --config-trajectory: $out"
grep -q "^start: ok (trajectory circle from the configuration file, config " <<<"$out" || fail "reply: $out"
[ "$(field '["trajectory_file"]')" = "" ] || fail "trajectory_file after --config-trajectory"
wait_until 60 status_is 's["state"] == "Running" and s["t_s"] >= 0.5' ||
  fail "not 0.5 s into the circle: state $(field '["state"]') ($(why))"
stop_daemon

# The telemetry: Approaching before each run, the lemniscate's references, then the circle's,
# and never a fault.
python3 - "$WORK/run.csv" <<'PY' || fail "telemetry wrong"
import math, sys
import telemetry
rows = telemetry.rows(sys.argv[1])
states = [r["state"] for r in rows]
assert "Fault" not in states, "a fault row"
runs = [i for i in range(1, len(rows)) if states[i] == "Approaching" and states[i - 1] != "Approaching"]
assert len(runs) == 2, f"{len(runs)} approaches, expected 2"
# The lemniscate passes through its centre (0.11, 0.11); the circle (49) never comes nearer to
# it than 0.0347 m.
def nearest_to_centre(lo, hi):
    return min(math.hypot(float(r["yd1"]) - 0.11, float(r["yd2"]) - 0.11)
               for r in rows[lo:hi] if r["state"] == "Running")
assert nearest_to_centre(runs[0], runs[1]) < 1e-3, "the first run is not the lemniscate"
assert nearest_to_centre(runs[1], len(rows)) > 0.03, "the second run is not the circle"
PY
echo "ok: telemetry shows both approaches, the lemniscate, then the circle"
