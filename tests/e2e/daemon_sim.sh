#!/usr/bin/env bash
# End-to-end: the built armctld on the simulated rig, driven as a user would drive it.
#   bash daemon_sim.sh BIN_DIR SOURCE_DIR
# ctest-timeout: 900
# (for a hang only: a sanitizer build on a slow, loaded machine can approach the default 300 s)
set -euo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"
bench_config "$WORK/sim.yaml"

"$BIN/armctld" --check-config "$WORK/sim.yaml" >/dev/null || fail "--check-config rejected the bench config"

# Phase A, as on the rig: autostart false. The daemon comes up Ready at 0 V and moves only on
# `armctl start`; `armctl stop` slows the arm to rest along the circle (run.stop_time_s) and
# holds it there (Holding, driven); `armctl release` ramps to 0 V and returns to Ready. The
# circle runs at 0.05 m/s here: after the release the arm is at rest and stays inside the limits.
overlay "$WORK/sim.yaml" "$WORK/manual.yaml" run.autostart=false trajectory.speed_mps=0.05
start_daemon "$WORK/manual.yaml" --telemetry "$WORK/manual.csv"
sleep 0.5
[ "$(field '["state"]')" = Ready ] || fail "autostart false: state is not Ready"
[ "$(field '["u"]')" = "[0.0, 0.0]" ] || fail "Ready but u = $(field '["u"]')"
if "$BIN/armctl" stop --socket "$SOCK" 2>/dev/null; then fail "stop in Ready was accepted"; fi
"$BIN/armctl" start --socket "$SOCK" >/dev/null || fail "armctl start failed"
# The loop takes a command at its next tick (however late a loaded machine runs it); then
# tracking for 1 s of trajectory time, past the approach from q(0), before the stop.
wait_until 30 status_is 's["state"] != "Ready"' || fail "the start was not taken"
[ "$(field '["state"]')" = Running ] || fail "state after start is $(field '["state"]') ($(why))"
wait_until 60 status_is 's["state"] != "Running" or s["t_s"] >= 1.0' || fail "not 1 s into the run"
[ "$(field '["state"]')" = Running ] || fail "state before the stop is $(field '["state"]') ($(why))"
# The human status reads the reply's fields (the JSON reader of the client).
human=$("$BIN/armctl" status --socket "$SOCK") || fail "armctl status failed"
echo "$human" | grep -q '^state        Running (fault: none)$' || fail "human status: $human"
echo "$human" | grep -qE '^gains        Kp=\[0\.8, 0\.8\] Ki=\[8, 8\] A=\[500, 500\] Ko=\[8, 6\]$' ||
  fail "human status gains: $human"
echo "$human" | grep -qE '^q \[rad\]      \[-?[0-9.e-]+, -?[0-9.e-]+\]$' || fail "human status q: $human"
"$BIN/armctl" stop --socket "$SOCK" >/dev/null || fail "armctl stop failed"
# The controlled stop takes run.stop_time_s (0.5 s) of the wall clock after it is taken.
wait_until 30 status_is 's["state"] not in ("Running", "Stopping")' || fail "the stop did not end"
[ "$(field '["state"]')" = Holding ] || fail "state after stop is $(field '["state"]') ($(why))"
if "$BIN/armctl" stop --socket "$SOCK" 2>/dev/null; then fail "stop in Holding was accepted"; fi
sleep 0.3
"$BIN/armctl" release --socket "$SOCK" >/dev/null || fail "armctl release failed"
# The ramp takes run.stop_ramp_s (50 periods) of the wall clock after the release is taken.
wait_until 30 status_is 's["state"] not in ("Holding", "Releasing")' || fail "the release did not end"
[ "$(field '["state"]')" = Ready ] || fail "state after release is $(field '["state"]') ($(why))"
# u is that of the last published tick, which follows the state change by a moment.
wait_until 10 status_is 's["u"] == [0, 0]' || fail "stopped but u = $(field '["u"]')"
stop_daemon 0 manual
python3 - "$WORK/manual.csv" <<'PY' || fail "manual-start telemetry wrong"
import sys
import telemetry
rows = telemetry.rows(sys.argv[1])
states = [r["state"] for r in rows]
tick = lambda i: int(rows[i]["tick"])
first_run = states.index("Running")
# Ready first, for the 0.5 s before `start`: counted in periods (tick numbers follow the wall
# clock), not rows, of which a loaded machine skips some.
assert tick(first_run) - tick(0) > 100, (tick(0), tick(first_run))
assert all(float(r["u1"]) == 0 and float(r["u2"]) == 0 for r in rows[:first_run])
stop = states.index("Stopping")
hold = states.index("Holding", stop)
# The controlled stop: run.stop_time_s = 0.5 s of ticks from the tick that took it to Holding.
assert 495 <= tick(hold) - tick(stop) <= 505, (tick(stop), tick(hold))
assert set(states[stop:hold]) == {"Stopping"}, set(states[stop:hold])
stop = states.index("Releasing", hold)
ready = states.index("Ready", stop)
ramp = [abs(float(r["u1"])) + abs(float(r["u2"])) for r in rows[stop:ready]]
# run.stop_ramp_s = 0.05 s = 50 periods from the tick that took the stop: Ready at the first
# tick 50 periods on, never before (periods skipped under load have no row, so count ticks).
ramp_periods = 0.05 / 0.001
assert tick(ready) - tick(stop) >= ramp_periods, (tick(stop), tick(ready))
assert tick(ready - 1) - tick(stop) < ramp_periods, (tick(stop), tick(ready - 1))
assert 1 <= len(ramp) <= ramp_periods, len(ramp)
assert all(b <= a + 1e-9 for a, b in zip(ramp, ramp[1:])), "ramp not monotone"
assert float(rows[-1]["u1"]) == 0 and float(rows[-1]["u2"]) == 0
PY

# Phase B, the bench: autostart true, SIGTERM while Running.

start_daemon "$WORK/sim.yaml" --duration 60 --telemetry "$WORK/run.csv" --summary "$WORK/summary.json"
[ "$(stat -c %a "$SOCK")" = 660 ] || fail "socket mode is $(stat -c %a "$SOCK"), expected 660"
# 1.5 s of tracking (trajectory time: the transient from q(0) is over), however late autostart
# was taken.
wait_until 60 status_is 's["state"] not in ("Ready", "Running") or s["t_s"] >= 1.5' ||
  fail "not 1.5 s into the run: state $(field '["state"]'), t $(field '["t_s"]') s"

"$BIN/armctl" status --json --socket "$SOCK" >"$WORK/status.json" || fail "armctl status failed"
python3 - "$WORK/status.json" <<'PY' || fail "status JSON is wrong"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["ok"] is True, s
assert s["state"] == "Running", s["state"]
assert s["tick"] > 500, s["tick"]
assert s["controller"] == "synthetic-velocity"
assert s["gains"]["Ki"] == [8, 8], s["gains"]
for key in ("min", "mean", "p50", "p99", "p999", "max"):
    assert key in s["wake_latency_us"] and key in s["exec_us"], key
assert len(s["config_hash"]) == 16
# null: a sanitizer build, where the sanitizer owns malloc and nothing is counted.
assert s["loop_allocations"] in (0, None), s["loop_allocations"]
assert abs(s["ec_m"]) < 0.01, s["ec_m"]
PY

# Bad requests get a JSON error; a stalled client holds nothing up; the daemon carries on.
python3 - "$SOCK" <<'PY' || fail "bad requests were not answered with errors"
import json, socket, sys, time
import armctl_socket
path = sys.argv[1]
ask = lambda payload: armctl_socket.ask(path, payload)
stalled = armctl_socket.connect(path)
stalled.sendall(b'{"cmd": "sta')          # never finishes its line
for bad, expect in [(b"garbage\n", "JSON object"),
                    (b'{"cmd": "launch"}\n', "unknown command"),
                    (b'{"cmd": "status", "x": 1}\n', "unknown field"),
                    (b'{"cmd": 5}\n', "must be a string"),
                    (b'{cmd: status}\n', "column 2"),
                    (b"{not json\n", "malformed"),
                    (b"{" + b" " * 5000 + b"}\n", "4096"),
                    (b"\x00\xff\xfe\n", "")]:
    r = ask(bad)
    assert r["ok"] is False and expect in r["error"], (bad[:20], r)
# The tail of an oversize line, arriving in a later read, is no request: here a stop.
s = armctl_socket.connect(path)
s.sendall(b" " * 4097)
time.sleep(0.3)
s.sendall(b'{"cmd": "stop"}\n{"cmd": "status"}\n')
data = armctl_socket.read_lines(s, 2)
assert data.count(b"\n") >= 2, data
s.close()
first, second = (json.loads(x) for x in data.decode().splitlines()[:2])
assert first["ok"] is False and "4096" in first["error"], first
assert second["ok"] is True and second["state"] == "Running", second
# A client that shuts its side down after the request (socat, nc -N) still gets the answer.
s = armctl_socket.connect(path)
s.sendall(b'{"cmd": "status"}\n')
s.shutdown(socket.SHUT_WR)
data = armctl_socket.read_lines(s, None)
s.close()
r = json.loads(data.decode())
assert r["ok"] is True and r["state"] == "Running", r
r = ask(b'{"cmd": "status"}\n')
assert r["ok"] is True and r["state"] == "Running", r
r = ask(b'{"cmd": "clear-fault"}\n')
assert r["ok"] is False and "no fault" in r["error"], r
stalled.close()
PY

# Long enough for the checks below: past the 2 s settle time of the contouring statistics, and
# over 2000 ticks run (a loaded machine skips periods, so this can take longer than 2 s).
wait_until 60 status_is 's["state"] != "Running" or (s["t_s"] >= 2.5 and s["ticks_run"] > 2000)' ||
  fail "the run did not reach 2.5 s and 2000 ticks"

stop_daemon
[ ! -e "$SOCK" ] || fail "socket left behind"

python3 - "$WORK/run.csv" "$WORK/summary.json" <<'PY' || fail "telemetry or summary wrong"
import json, sys
import telemetry
rows = telemetry.rows(sys.argv[1])
assert len(rows) > 2000, len(rows)
for col in ("t", "q1", "q2", "y1", "y2", "yd1", "yd2", "u1", "u2", "ec", "omega_d1", "theta1",
            "xi1", "wake_latency_us", "exec_us"):
    assert col in rows[0], col
states = [r["state"] for r in rows]
# SIGTERM is a category 1 stop: the controlled stop along the path (Stopping, run.stop_time_s =
# 0.5 s), then the release ramp to 0 V (Releasing, run.stop_ramp_s = 50 periods), then Ready.
last_releasing = len(states) - 1 - states[::-1].index("Releasing")
after = rows[last_releasing + 1:]
assert after, "no row after the release ramp"
assert all(r["state"] == "Ready" and float(r["u1"]) == 0.0 and float(r["u2"]) == 0.0
           for r in after), after
running = [r for r in rows if r["state"] == "Running"]
assert any(abs(float(r["u1"])) > 0.05 for r in running), "the arm never moved"
# Counted in tick numbers: periods skipped under load have no row.
stopping = [int(r["tick"]) for r in rows if r["state"] == "Stopping"]
releasing = [int(r["tick"]) for r in rows if r["state"] == "Releasing"]
assert stopping and releasing, "no Stopping or no Releasing row"
assert stopping[-1] < releasing[0], (stopping[-1], releasing[0])
assert 495 <= releasing[0] - stopping[0] <= 510, (stopping[0], releasing[0])
assert int(after[0]["tick"]) - releasing[0] >= 50 > releasing[-1] - releasing[0], (releasing, after[0]["tick"])
ramp = [abs(float(r["u1"])) + abs(float(r["u2"])) for r in rows if r["state"] == "Releasing"]
assert all(b <= a + 1e-9 for a, b in zip(ramp, ramp[1:])), "ramp not monotone"
s = json.load(open(sys.argv[2]))
assert s["state"] == "Ready" and s["ticks_run"] > 2000, s
assert s["telemetry_dropped"] == 0, s["telemetry_dropped"]
# null: a sanitizer build, where the sanitizer owns malloc and nothing is counted.
assert s["loop_allocations"] in (0, None), s["loop_allocations"]
# Tracking, as a functional check: 1 cm. A sanitizer build's tick is many times slower and
# overruns often on a shared machine, so there it only has to track at all (5 cm).
limit = 0.01 if s["loop_allocations"] is not None else 0.05
# The summary's figure is the writer's statistics over every Running tick after the settle time,
# which are exactly the CSV's rows (none dropped): equal to the CSV's own p-p, whatever the
# machine did (a stall of a loaded VM can make it centimetres; the bound below is the calm one).
settled = [float(r["ec"]) for r in rows if r["state"] == "Running" and float(r["t"]) >= 2.0]
assert settled, "no Running row after the settle time"
assert abs(s["contour_pp_m"] - (max(settled) - min(settled))) <= 1e-8, (s["contour_pp_m"], max(settled) - min(settled))
# The 1 cm bound is about the controller, not the machine: a stall of the VM holds the last
# voltage on the simulated arm for its whole length (the plant runs on), which no controller
# can help. So it is checked on the Running rows after the 2 s settle that are also at least
# 2 s past any skipped period (a tick-number gap): a held voltage is a disturbance, given the
# same settle time as the start's jump (0.2 s was too short: 1.7 cm under load).
ticks = [int(r["tick"]) for r in rows]
last_gap = None
calm = []
for i, r in enumerate(rows):
    if i > 0 and ticks[i] != ticks[i - 1] + 1:
        last_gap = ticks[i]
    if r["state"] == "Running" and float(r["t"]) >= 2.0 and (last_gap is None or ticks[i] - last_gap >= 2000):
        calm.append(float(r["ec"]))
if len(calm) >= 100:
    assert max(calm) - min(calm) < limit, (max(calm) - min(calm), len(calm))
else:
    print(f"tracking bound not checked: only {len(calm)} rows clear of skipped periods")
PY
grep -q "stopped at 0 V" "$WORK/out" || fail "no exit summary printed"

# Phase C: a bounded run that faults ends with exit 1 (it could never reach its duration):
# a command beyond limits.u_max_V under u_policy fault (2 V: feasible for the circle by
# the model, but the entry onto it takes 4.4 V).
overlay "$WORK/sim.yaml" "$WORK/fault.yaml" 'limits.u_max_V=[2.0, 2.0]' limits.u_policy=fault
# (`timeout` only guards against a hang: a sanitizer build on a loaded machine starts slowly.)
rc=0
timeout 120 "$BIN/armctld" --config "$WORK/fault.yaml" --duration 30 --summary "$WORK/fault.json" \
  >/dev/null 2>"$WORK/err" || rc=$?
[ "$rc" = 1 ] || fail "a faulted --duration run exited $rc, expected 1"
grep -q "ended by a fault: command beyond limits.u_max_V" "$WORK/err" || fail "fault not named"
python3 -c "import json,sys; s=json.load(open(sys.argv[1])); assert s['state']=='Fault' and s['u']==[0,0], s" \
  "$WORK/fault.json" || fail "faulted summary wrong"
# Phase D: telemetry onto a full disk (/dev/full). The loop runs on (the writer is another
# thread); the error is logged, in the status, and fails the run at its end.
rc=0
timeout 120 "$BIN/armctld" --config "$WORK/sim.yaml" --duration 1 --telemetry /dev/full \
  --summary "$WORK/full.json" >/dev/null 2>"$WORK/err" || rc=$?
[ "$rc" = 1 ] || fail "a run whose telemetry could not be written exited $rc, expected 1"
grep -q "/dev/full: telemetry write failed (No space left on device)" "$WORK/err" ||
  fail "telemetry write failure not named: $(tail -3 "$WORK/err")"
python3 - "$WORK/full.json" <<'PY' || fail "summary of the full-disk run wrong"
import json, sys
s = json.load(open(sys.argv[1]))
assert "No space left on device" in s["telemetry_error"], s["telemetry_error"]
# The loop ran on through the --duration's 1000 periods (ticks run plus periods a loaded machine
# made it skip; the ticks alone depend on the machine).
assert s["telemetry_rows"] == 0 and s["ticks_run"] > 0 and s["state"] == "Ready", s
assert s["ticks_run"] + s["missed_periods"] >= 1000, s
assert s["fault"] == "none", s["fault"]
PY
# Phase E: a second run onto the same telemetry file keeps the first as run.csv.1.
rows_before=$(wc -l <"$WORK/run.csv")
timeout 120 "$BIN/armctld" --config "$WORK/sim.yaml" --duration 1 --telemetry "$WORK/run.csv" \
  --summary "$WORK/second.json" >/dev/null 2>"$WORK/err" || fail "second run onto run.csv: $(tail -3 "$WORK/err")"
[ "$(wc -l <"$WORK/run.csv.1")" = "$rows_before" ] || fail "the first run's telemetry was not kept as run.csv.1"
# run.csv is the new run and only it: its rows are those the second run wrote (a count that does
# not depend on how long either run took), from its tick 0.
python3 - "$WORK/run.csv" "$WORK/second.json" <<'PY' || fail "run.csv is not the new run"
import json, sys
import telemetry
rows = telemetry.rows(sys.argv[1])
s = json.load(open(sys.argv[2]))
assert len(rows) == s["telemetry_rows"] > 0, (len(rows), s["telemetry_rows"])
assert int(rows[0]["tick"]) == 0, rows[0]["tick"]
PY
echo "daemon_sim: ok"
