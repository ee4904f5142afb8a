#!/usr/bin/env bash
# End-to-end fault injection: the built armctld on the sim backend, once per
# fault (plant.faults: encoder glitch, frozen encoder, D/A write failure, corrupted parameter, a
# push into the workspace limit, a lost amplifier phase into a joint limit; and SIGSTOP for
# 0.5 s), and a payload that raises the tracking error without a fault. For each: `armctl status --json` says
# Fault with the right reason, the telemetry row of the fault tick has u = 0 V, every tick is in
# the CSV (no gap but the stall's skipped periods), no telemetry dropped, and SIGTERM ends the
# daemon with exit 0.
#   bash fault_injection.sh BIN_DIR SOURCE_DIR
# ctest-timeout: 900
# (for a hang only: a sanitizer build on a slow, loaded machine can approach the default 300 s)
# ctest-run-serial: nine daemon runs timed by the wall clock (a precaution: the stall case does not rely on a quiet CPU)
set -euo pipefail
BIN=$1
SRC=$2
command -v python3 >/dev/null || { echo "SKIP: python3 not installed" >&2; exit 77; }
. "$SRC/tests/e2e/lib/daemon.sh"
STALL_LIMIT_MS=100
STALL_STOP_S=0.5
# bench_config raises the overrun and stall limits (a burst of overruns or a late wake-up on a
# shared machine must not fault these runs); the stall case sets STALL_LIMIT_MS itself.
bench_config "$WORK/base.yaml"
grep -q "^  faults: \[\]" "$WORK/base.yaml" || fail "config/sim.yaml has no 'faults: []' line"

# run NAME FAULTS REASON [stall]: one daemon run with plant.faults = FAULTS.
run() {
  local name=$1 faults=$2 reason=$3 stall=${4:-}
  local cfg=$WORK/$name.yaml csv=$WORK/$name.csv
  mkdir -p "$WORK/bb-$name"
  # shellcheck disable=SC2086  # EXTRA_KEYS: more KEY=VALUE words for this run
  overlay "$WORK/base.yaml" "$cfg" plant.faults="$faults" blackbox.dir="$WORK/bb-$name" \
    ${stall:+loop.stall_limit_ms=$STALL_LIMIT_MS} ${EXTRA_KEYS:-}
  "$BIN/armctld" --check-config "$cfg" >/dev/null || fail "$name: --check-config rejected $faults"
  start_daemon "$cfg" --telemetry "$csv" --summary "$WORK/$name.json"
  if [ -n "$stall" ]; then
    # Tracking for a while first, so that the row before the fault is Running.
    wait_until 60 status_is 's["state"] != "Ready" and (s["state"] != "Running" or s["t_s"] >= 1.0)' ||
      fail "$name: not Running"
    kill -STOP "$DPID"
    sleep "$STALL_STOP_S"
    kill -CONT "$DPID"
  fi
  # The injected faults fire 1.0 s after Running begins; a frozen encoder takes 0.15 s more.
  wait_until 60 status_is 's["state"] == "Fault"' || fail "$name: state $(field '["state"]'), expected Fault"
  # Some ticks in Fault after it, for the latching check: counted, not timed (a loaded machine
  # skips periods).
  local ticks
  ticks=$(field '["ticks_run"]')
  wait_until 60 status_is "s['ticks_run'] >= $ticks + 150" || fail "$name: the loop stopped ticking in Fault"
  "$BIN/armctl" status --json --socket "$SOCK" >"$WORK/$name.status"
  stop_daemon 0 "$name"
  python3 - "$WORK/$name.status" "$WORK/$name.json" "$csv" "$reason" "$name" "$stall" "$STALL_LIMIT_MS" \
    "$WORK/bb-$name" "$cfg" <<'PY' ||
import glob, json, os, sys
import telemetry
status, summary, path, reason, name, stall, stall_limit_ms, bb_dir, cfg = sys.argv[1:10]
st = json.load(open(status))
assert st["state"] == "Fault", st["state"]
reasons = reason.split("||")  # the reasons the case accepts
assert st["fault"] in reasons, f"reason {st['fault']!r}, expected {reason!r}"
assert st["u"] == [0, 0], st["u"]
sm = json.load(open(summary))
assert sm["state"] == "Fault" and sm["fault"] == st["fault"], (sm["state"], sm["fault"])
assert sm["telemetry_dropped"] == 0, sm["telemetry_dropped"]
rows = telemetry.rows(path)
assert len(rows) == sm["telemetry_rows"], (len(rows), sm["telemetry_rows"])
ticks = [int(r["tick"]) for r in rows]
assert ticks[0] == 0, ticks[0]
fault = next(i for i, r in enumerate(rows) if r["state"] == "Fault")
f = rows[fault]
assert float(f["u1"]) == 0 and float(f["u2"]) == 0, ("u at the fault tick", f["u1"], f["u2"])
assert int(f["fault"]) != 0
prev = rows[fault - 1]
assert prev["state"] == "Running" and (float(prev["u1"]) != 0 or float(prev["u2"]) != 0), prev
assert all(r["state"] == "Fault" and float(r["u1"]) == 0 and float(r["u2"]) == 0
           for r in rows[fault:]), "not latched at 0 V"
assert len(rows) - fault > 100, "too few ticks after the fault"  # the script waited for 150
# Every tick the loop ran is a row; the only gaps are the periods it skipped (overruns on this
# shared machine, and the stall), exactly as many as it counted.
assert len(rows) == sm["ticks_run"], (len(rows), sm["ticks_run"])
gaps = [(a, b) for a, b in zip(ticks, ticks[1:]) if b != a + 1]
assert all(b > a for a, b in gaps), "ticks out of order"
# ... and the periods the last row's overrun skipped, which no later row shows (SIGTERM came
# first): floor((latency + exec) / T) of that row (runtime/loop_clock.h, plan_next_deadline).
tail = sm["missed_periods"] - sum(b - a - 1 for a, b in gaps)
late = (float(rows[-1]["wake_latency_us"]) + float(rows[-1]["exec_us"])) / 1e3  # [periods]
assert tail >= 0 and -1e-3 <= late - tail < 1 + 1e-3, (gaps, sm["missed_periods"], tail, late)
if stall:
    # The stop: a wake-up (or a tick's end) more than stall_limit_ms after its deadline, so one
    # gap of more than that many periods. The tick that woke late keeps its index and faults,
    # then the skip follows; if the stop landed inside a tick, the tick after the skip faults.
    # A busy machine may add long gaps of its own, before the fault (a wake-up just under the
    # limit late: a run may skip exactly 100 periods at 100 ms and rightly not fault)
    # or after it (the loop runs on, at 0 V): the stop's is the long gap at the fault tick.
    stop = [(a, b) for a, b in gaps if b - a >= int(stall_limit_ms) and ticks[fault] in (a, b)]
    assert len(stop) == 1, (gaps, ticks[fault])
# The black box: one file, the last 5 s of ticks ending with the fault tick at 0 V, with the
# status and the config in force beside it, readable as telemetry.
boxes = glob.glob(os.path.join(bb_dir, "blackbox-*-tick*.csv"))
assert len(boxes) == 1, boxes
assert sm["blackbox_file"] == boxes[0], (sm["blackbox_file"], boxes)
box = telemetry.rows(boxes[0])
assert box[-1]["state"] == "Fault" and int(box[-1]["tick"]) == ticks[fault], box[-1]
assert float(box[-1]["u1"]) == 0 and float(box[-1]["u2"]) == 0, box[-1]
assert box[-2]["state"] == "Running", box[-2]
assert len(box) <= 5000 and int(box[-1]["tick"]) - int(box[0]["tick"]) < 5000 + sm["missed_periods"], len(box)
assert box == rows[fault + 1 - len(box):fault + 1], "the black box is not the telemetry's last ticks"
bs = json.load(open(boxes[0] + ".status.json"))
assert bs["state"] == "Fault" and bs["fault"] == st["fault"], bs["fault"]
assert open(boxes[0] + ".yaml").read() == open(cfg).read(), "the config beside it differs"
print(f"{name}: Fault '{st['fault']}' at tick {ticks[fault]} (t = {f['t']} s), u = {f['u1']}, {f['u2']} V "
      f"in that row; {len(rows)} rows, {sm['missed_periods']} skipped periods {gaps}, dropped 0")
PY
    fail "$name: telemetry or status wrong"
}

run glitch "[{kind: encoder_glitch, at_s: 1.0, joint: 2, counts: 500}]" \
  "encoder jump beyond limits.max_joint_speed_rad_s"
run freeze "[{kind: encoder_freeze, at_s: 1.0, joint: 1}]" \
  "encoder frozen: count unchanged beyond limits.encoder_frozen_s under |u| >= limits.encoder_frozen_u_V"
run dac "[{kind: dac_write_fail, at_s: 1.0}]" "HAL write failed"
grep -q "injected fault: D/A write failed" "$WORK/err" || fail "dac: the HAL's error text was not logged"
run corrupt "[{kind: corrupt_parameter, at_s: 1.0, joint: 1}]" "non-finite command"
run stall "[]" "loop stalled beyond loop.stall_limit_ms" stall
# A load on the arm: a 12 V push on joint 2, beyond its 10 V D/A, folds the arm until the tip
# comes too near the base.
run push "[{kind: external_torque, at_s: 1.0, joint: 2, torque_V: 12, duration_s: 0.5}]" "workspace limit"
# A lost phase on joint 1 under joint-1 limits just around the circle's 50.4..103.3 deg: the
# joint, no longer driven, either drifts out of them or stays on one count under the
# controller's growing command (which the frozen-encoder rule cannot tell from a stuck counter);
# which comes first depends on where the circle is at 1.0 s. Either fault writes 0 V.
EXTRA_KEYS="limits.q_min_deg=[40,5] limits.q_max_deg=[108,175]" \
  run lost_phase "[{kind: amplifier_loss, at_s: 1.0, joint: 1, gain: 0.0}]" \
  "joint limit||encoder frozen: count unchanged beyond limits.encoder_frozen_s under |u| >= limits.encoder_frozen_u_V"

# A payload at 2.0 s (theta_1..6 some 1.5x, a mass on link 2; the approach's transient from q(0)
# is over by then): no fault, but the tracking error of the 0.5 s after it is several times that
# of the 0.5 s before (offline, 0.23 and 2.7 mm).
overlay "$WORK/base.yaml" "$WORK/payload.yaml" \
  "plant.faults=[{kind: payload, at_s: 2.0, theta: [0.0720, 0.0060, 0.0055, 0.0240, 0.0350, 0.0260, 0.0070, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]}]"
start_daemon "$WORK/payload.yaml" --telemetry "$WORK/payload.csv"
wait_until 60 status_is 's["state"] != "Running" or s["t_s"] >= 2.7' || fail "payload: not 2.7 s into the run"
[ "$(field '["state"]')" = Running ] || fail "payload: state $(field '["state"]') (fault $(field '["fault"]'))"
stop_daemon 0 payload
python3 - "$WORK/payload.csv" <<'PY' || fail "payload: the tracking error did not rise after it"
import math, sys
import telemetry
rows = [r for r in telemetry.rows(sys.argv[1]) if r["state"] == "Running"]
def rms(a, b):
    e = [float(r["etrack"]) for r in rows if a <= float(r["t"]) < b]
    return math.sqrt(sum(x * x for x in e) / len(e))
before, after = rms(1.5, 2.0), rms(2.0, 2.5)
print(f"payload: RMS tracking error {before * 1e3:.3f} mm in the 0.5 s before it, {after * 1e3:.3f} mm after")
assert after > 3 * before, (before, after)
PY

# plant.faults is restart-only: a reload that changes it is refused, naming the key.
overlay "$WORK/base.yaml" "$WORK/reload.yaml" "plant.faults=[]"
start_daemon "$WORK/reload.yaml"
overlay "$WORK/reload.yaml" "$WORK/reload.yaml" "plant.faults=[{kind: dac_write_fail, at_s: 1.0}]"
if out=$("$BIN/armctl" reload --socket "$SOCK" 2>&1); then fail "reload changing plant.faults was applied"; fi
echo "$out" | grep -q "plant.faults differs and needs a restart" || fail "reload refusal: $out"
stop_daemon 0 reload
echo "fault_injection: all seven faults end in Fault at 0 V in their tick, telemetry complete; a payload raises the tracking error"
