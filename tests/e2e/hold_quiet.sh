#!/usr/bin/env bash
# End-to-end: Holding on the built armctld (sim backend, 2000 counts/rev) is quiet with both
# controllers: start (smooth approach), 3 s of the circle, `armctl stop`, then 3 s of Holding
# from the telemetry after the arrival's first 0.5 s (the inverse-dynamics stop ends with the
# tip some 2.4 mm behind the point, its tracking lag; the arrival's u RMS is printed): u RMS at
# most 0.05 V on each joint, at most 10 count changes a second on each encoder, the measured tip
# within 1 mm of the hold point (the true tip's 0.5 mm is judged in tests/unit/runtime/test_hold.cpp,
# on the plant's state), the same figures for both controllers.
#   bash hold_quiet.sh BIN_DIR SOURCE_DIR
# ctest-run-serial: two daemon runs timed by the wall clock
set -euo pipefail
BIN=$1
SRC=$2
command -v python3 >/dev/null || { echo "SKIP: python3 not installed" >&2; exit 77; }
. "$SRC/tests/e2e/lib/daemon.sh"
bench_config "$WORK/base.yaml"

for controller in ${HOLD_CONTROLLERS:-synthetic-velocity inverse-dynamics}; do
  cfg=$WORK/$controller.yaml csv=$WORK/$controller.csv
  overlay "$WORK/base.yaml" "$cfg" run.autostart=false run.approach=smooth controller.type="$controller"
  start_daemon "$cfg" --telemetry "$csv"
  "$BIN/armctl" start --socket "$SOCK" >/dev/null || fail "$controller: armctl start failed"
  wait_until 120 status_is 's["state"] not in ("Ready", "Approaching", "Running") or s["t_s"] >= 3.0' ||
    fail "$controller: not 3 s into the circle"
  [ "$(field '["state"]')" = Running ] || fail "$controller: state $(field '["state"]') before the stop"
  "$BIN/armctl" stop --socket "$SOCK" >/dev/null || fail "$controller: armctl stop failed"
  wait_until 30 status_is 's["state"] not in ("Running", "Stopping")' || fail "$controller: the stop did not end"
  # 3 s of Holding counted in periods (the status' tick follows the wall clock), plus a margin.
  hold_tick=$(field '["tick"]')
  wait_until 60 status_is "s['state'] != 'Holding' or s['tick'] >= $hold_tick + 3800" ||
    fail "$controller: Holding did not last 3.8 s"
  [ "$(field '["state"]')" = Holding ] ||
    fail "$controller: state $(field '["state"]') in the hold (fault $(field '["fault"]'))"
  stop_daemon 0 "$controller"
  python3 - "$csv" "$controller" <<'PY' || fail "$controller: the hold is not quiet"
import math, sys
import telemetry
path, controller = sys.argv[1:3]
rows = telemetry.rows(path)
start = next(i for i, r in enumerate(rows) if r["state"] == "Holding")
t0 = int(rows[start]["tick"])
# The arrival's 0.5 s and the next 3 s of Holding, by tick number; a loaded machine skips
# periods, which have no row.
arrival = [r for r in rows[start:] if int(r["tick"]) < t0 + 500]
hold = [r for r in rows[start:] if t0 + 500 <= int(r["tick"]) < t0 + 3500]
assert all(r["state"] == "Holding" and r["fault"] == "0" for r in arrival + hold), "left Holding"
assert len(hold) > 2000, f"only {len(hold)} rows in 3 s of Holding"
u_arrival = max(math.sqrt(sum(float(r[f"u{j}"]) ** 2 for r in arrival) / len(arrival))
                for j in (1, 2))
u_rms = [math.sqrt(sum(float(r[f"u{j}"]) ** 2 for r in hold) / len(hold)) for j in (1, 2)]
flips = [sum(a[f"q{j}"] != b[f"q{j}"] for a, b in zip(hold, hold[1:])) / 3.0 for j in (1, 2)]
etrack = max(float(r["etrack"]) for r in hold)
print(f"{controller}: arrival (0.5 s) u rms {u_arrival:.4f} V; then 3 s of Holding, {len(hold)} "
      f"rows: u rms {u_rms[0]:.4f}, {u_rms[1]:.4f} V; {flips[0]:.1f}, {flips[1]:.1f} count changes/s; measured tip within {etrack * 1e3:.3f} mm")
assert max(u_rms) <= 0.05, u_rms
assert max(flips) <= 10.0, flips
assert etrack <= 1e-3, etrack
PY
done
echo "PASS"
