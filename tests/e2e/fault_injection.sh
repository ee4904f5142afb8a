#!/usr/bin/env bash
# End-to-end fault injection (issue 8, item 6): the built armctld on the sim backend, once per
# fault (plant.faults: encoder glitch, frozen encoder, D/A write failure, corrupted parameter;
# and SIGSTOP for 50 ms). For each: `armctl status --json` says Fault with the right reason, the
# telemetry row of the fault tick has u = 0 V, every tick is in the CSV (no gap but the stall's
# skipped periods), no telemetry dropped, and SIGTERM ends the daemon with exit 0.
#   bash fault_injection.sh BIN_DIR SOURCE_DIR
# ctest-run-serial: the stall case keeps the shipped 20 ms stall limit, which a loaded CPU could trip early
set -euo pipefail
BIN=$1
SRC=$2
command -v python3 >/dev/null || { echo "SKIP: python3 not installed" >&2; exit 77; }
WORK=$(mktemp -d)
DPID=
cleanup() {
  [ -n "$DPID" ] && kill -9 "$DPID" 2>/dev/null || true
  rm -rf "$WORK"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*" >&2
  echo "--- daemon stderr" >&2
  tail -30 "$WORK/err" >&2 || true
  exit 1
}

SOCK=$WORK/armctl.sock
# Shared, noisy machines: a burst of overruns must not fault these runs, nor a late wake-up
# (loop.stall_limit_ms 1000), except in the stall case, which keeps the shipped 20 ms.
sed -e "s#^  path: /tmp/armctl-sim.sock#  path: $SOCK#" -e "s/^  overrun_limit: 3 /  overrun_limit: 1000 /" \
  -e "s/^  stall_limit_ms: 20 /  stall_limit_ms: 1000 /" \
  "$SRC/config/sim.yaml" >"$WORK/base.yaml"
grep -q "^  stall_limit_ms: 1000 " "$WORK/base.yaml" || fail "could not raise stall_limit_ms"
grep -q "^  faults: \[\]" "$WORK/base.yaml" || fail "config/sim.yaml has no 'faults: []' line"

# run NAME FAULTS REASON [stall]: one daemon run with plant.faults = FAULTS.
run() {
  local name=$1 faults=$2 reason=$3 stall=${4:-}
  local cfg=$WORK/$name.yaml csv=$WORK/$name.csv
  sed -e "s/^  faults: \[\]/  faults: $faults/" "$WORK/base.yaml" >"$cfg"
  [ -n "$stall" ] && sed -i -e "s/^  stall_limit_ms: 1000 /  stall_limit_ms: 20 /" "$cfg"
  "$BIN/armctld" --check-config "$cfg" >/dev/null || fail "$name: --check-config rejected $faults"
  "$BIN/armctld" --config "$cfg" --telemetry "$csv" --summary "$WORK/$name.json" \
    >"$WORK/out" 2>"$WORK/err" &
  DPID=$!
  for _ in $(seq 100); do [ -S "$SOCK" ] && break; sleep 0.05; done
  [ -S "$SOCK" ] || fail "$name: socket $SOCK did not appear"
  if [ -n "$stall" ]; then
    sleep 1.5
    kill -STOP "$DPID"
    sleep 0.05
    kill -CONT "$DPID"
  fi
  # The injected faults fire 1.0 s after Running begins; a frozen encoder takes 0.15 s more.
  local state=
  for _ in $(seq 60); do
    state=$("$BIN/armctl" status --json --socket "$SOCK" |
      python3 -c 'import json,sys; print(json.load(sys.stdin)["state"])')
    [ "$state" = Fault ] && break
    sleep 0.1
  done
  [ "$state" = Fault ] || fail "$name: state $state, expected Fault"
  sleep 0.3  # some ticks in Fault after it, for the latching check
  "$BIN/armctl" status --json --socket "$SOCK" >"$WORK/$name.status"
  kill -TERM "$DPID"
  local rc=0
  wait "$DPID" || rc=$?
  DPID=
  [ "$rc" = 0 ] || fail "$name: armctld exited $rc after SIGTERM"
  python3 - "$WORK/$name.status" "$WORK/$name.json" "$csv" "$reason" "$name" "$stall" <<'PY' ||
import csv, json, sys
status, summary, path, reason, name, stall = sys.argv[1:7]
st = json.load(open(status))
assert st["state"] == "Fault", st["state"]
assert st["fault"] == reason, f"reason {st['fault']!r}, expected {reason!r}"
assert st["u"] == [0, 0], st["u"]
sm = json.load(open(summary))
assert sm["state"] == "Fault" and sm["fault"] == reason, (sm["state"], sm["fault"])
assert sm["telemetry_dropped"] == 0, sm["telemetry_dropped"]
rows = list(csv.DictReader(open(path)))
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
assert len(rows) - fault > 100, "too few ticks after the fault"
# Every tick the loop ran is a row; the only gaps are the periods it skipped (overruns on this
# shared machine, and the stall), exactly as many as it counted.
assert len(rows) == sm["ticks_run"], (len(rows), sm["ticks_run"])
gaps = [(a, b) for a, b in zip(ticks, ticks[1:]) if b != a + 1]
assert all(b > a for a, b in gaps), "ticks out of order"
assert sum(b - a - 1 for a, b in gaps) == sm["missed_periods"], (gaps, sm["missed_periods"])
if stall:
    # The 50 ms stop: one gap of at least 50 periods. The tick that woke late keeps its index
    # and faults, then the skip follows; if the stop landed inside a tick, the tick after the
    # skip faults.
    # A busy machine may add long gaps of its own after the fault (the loop runs on, at 0 V);
    # the first long one is the stop's.
    stop = [(a, b) for a, b in gaps if b - a >= 50]
    assert stop and ticks[fault] in stop[0], (gaps, ticks[fault])
print(f"{name}: Fault '{reason}' at tick {ticks[fault]} (t = {f['t']} s), u = {f['u1']}, {f['u2']} V "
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

# plant.faults is restart-only: a reload that changes it is refused, naming the key.
sed -e "s/^  faults: \[\]/  faults: []/" "$WORK/base.yaml" >"$WORK/reload.yaml"
"$BIN/armctld" --config "$WORK/reload.yaml" >"$WORK/out" 2>"$WORK/err" &
DPID=$!
for _ in $(seq 100); do [ -S "$SOCK" ] && break; sleep 0.05; done
sed -i -e "s/^  faults: \[\]/  faults: [{kind: dac_write_fail, at_s: 1.0}]/" "$WORK/reload.yaml"
if out=$("$BIN/armctl" reload --socket "$SOCK" 2>&1); then fail "reload changing plant.faults was applied"; fi
echo "$out" | grep -q "plant.faults differs and needs a restart" || fail "reload refusal: $out"
kill -TERM "$DPID"
wait "$DPID" || fail "armctld (reload) did not exit 0"
DPID=
echo "fault_injection: all five faults end in Fault at 0 V in their tick, telemetry complete"
