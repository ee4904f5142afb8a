#!/usr/bin/env bash
# End-to-end telemetry stream on the sim daemon (docs/live-scope.md): subscribers with their own
# columns and rates get frames at their decimation and the events at their tick (the first
# state, a stop, a reload); a bad subscription is an error reply on a connection that stays a
# control connection; status counts each subscriber; the stream runs on its own thread, off the
# loop's CPU; a subscriber that hangs up is gone from status; the daemon's stop ends every stream.
#   bash stream.sh BIN_DIR SOURCE_DIR
# ctest-timeout: 600
set -euo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"
bench_config "$WORK/sim.yaml"
start_daemon "$WORK/sim.yaml" --telemetry "$WORK/run.csv"
wait_until 60 status_is 's["state"] == "Running"' || fail "the daemon did not reach Running"
grep -qx armctl-stream /proc/"$DPID"/task/*/comm || fail "no thread named armctl-stream"

# The subscribers: a client per line of $WORK/subs ("NAME RATE COLUMNS-JSON"), each writing what
# it receives to $WORK/NAME.lines until the daemon ends the stream or it is killed.
cat >"$WORK/subscribe.py" <<'PY'
import json, sys
import armctl_socket
sock, rate, columns, out = sys.argv[1], float(sys.argv[2]), json.loads(sys.argv[3]), sys.argv[4]
s = armctl_socket.connect(sock, timeout=None)
req = {"cmd": "subscribe", "rate_hz": rate}
if columns:
    req["columns"] = columns
s.sendall(json.dumps(req).encode() + b"\n")
with open(out, "w", buffering=1) as f:
    for line in s.makefile("r"):
        f.write(line)
PY
python3 "$WORK/subscribe.py" "$SOCK" 100 '["y1","y2","ec","state"]' "$WORK/a.lines" &
A=$!
python3 "$WORK/subscribe.py" "$SOCK" 1000 '[]' "$WORK/b.lines" &
B=$!
lines() { cat "$WORK/$1.lines" 2>/dev/null | wc -l; }
has_lines() { (($(lines "$1") >= $2)); }
wait_until 60 has_lines a 50 || fail "subscriber a got $(lines a) lines"
wait_until 60 has_lines b 500 || fail "subscriber b got $(lines b) lines"
wait_until 30 status_is 'len(s["stream"]["subscribers"]) == 2' ||
  fail "status does not show two subscribers: $(field '["stream"]')"
status_is 'sorted(x["rate_hz"] for x in s["stream"]["subscribers"]) == [100.0, 1000.0]' ||
  fail "status shows the wrong rates: $(field '["stream"]')"

# A stop and a reload while they watch: each an event at its tick.
"$BIN/armctl" stop --socket "$SOCK" >/dev/null || fail "stop refused"
wait_until 60 grep -q '"to":"Holding"' "$WORK/a.lines" || fail "no state event for Holding"
overlay "$WORK/sim.yaml" "$WORK/retuned.yaml" 'controller.synthetic_velocity.Kp=[0.9, 0.9]'
"$BIN/armctl" reload "$WORK/retuned.yaml" --socket "$SOCK" >/dev/null || fail "reload refused"
wait_until 60 grep -q '"type":"reload"' "$WORK/b.lines" || fail "no reload event"

# A bad subscription is refused, and the connection goes on as a control connection.
reply=$(python3 - "$SOCK" <<'PY'
import sys
import armctl_socket
s = armctl_socket.connect(sys.argv[1], timeout=30)
s.sendall(b'{"cmd":"subscribe","columns":["y1","bogus"]}\n{"cmd":"status"}\n')
f = s.makefile("r")
print(f.readline().strip())
print(f.readline()[:12])
PY
)
echo "$reply" | grep -qF "no telemetry column 'bogus'" || fail "bad subscription: $reply"
echo "$reply" | grep -qF '{"ok":true,' || fail "the refused subscriber's status went unanswered"

# What a subscriber got: the ack, frames at its rate with its columns in order, events.
kill "$A"
wait "$A" 2>/dev/null || true
python3 - "$WORK/a.lines" "$WORK/b.lines" <<'PY' || fail "the streams are not what was asked for"
import json, sys
a = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
b = [json.loads(l) for l in open(sys.argv[2]) if l.strip()]
assert a[0]["ok"] and a[0]["decimation"] == 10 and a[0]["columns"] == ["y1", "y2", "ec", "state"], a[0]
assert b[0]["decimation"] == 1 and len(b[0]["columns"]) > 20, b[0]
frames = [x for x in a if x.get("type") == "frame"]
ticks = [f["tick"] for f in frames]
assert all(t % 10 == 0 for t in ticks), "a frame off the decimation"
# A loaded machine makes the loop miss periods (their ticks never happen: status
# missed_periods); the stream itself loses nothing (dropped stays 0), so every gap is whole
# decimations (a sanitizer build on a loaded machine misses many).
gaps = [y - x for x, y in zip(ticks, ticks[1:])]
assert all(g > 0 and g % 10 == 0 for g in gaps), "frames out of order or off the decimation"
assert sum(g == 10 for g in gaps) >= 0.5 * len(gaps), f"too many gaps: {sorted(set(gaps))}"
assert list(frames[0].keys()) == ["type", "time_s", "tick", "dropped", "y1", "y2", "ec", "state"], frames[0]
assert all(abs(f["time_s"] - f["tick"] * 0.001) < 1e-9 for f in frames)
first = next(x for x in a if x.get("type") == "state")
assert first["from"] is None and first["to"] == "Running", first
states = [(x["from"], x["to"]) for x in a if x.get("type") == "state"][1:]
assert ("Running", "Stopping") in states and ("Stopping", "Holding") in states, states
reload = next(x for x in b if x.get("type") == "reload")
assert reload["config_version"] == 2, reload
assert all(f["dropped"] == 0 for f in frames)
print(f"a: {len(frames)} frames at 100 Hz; b: {sum(1 for x in b if x.get('type') == 'frame')} at 1 kHz")
PY
wait_until 30 status_is 'len(s["stream"]["subscribers"]) == 1' ||
  fail "the subscriber that hung up is still in status: $(field '["stream"]')"

# The daemon's stop ends the stream that is left, with its reason.
stop_daemon
wait "$B" 2>/dev/null || true
tail -1 "$WORK/b.lines" | grep -qF '{"type":"end","reason":"the daemon is stopping"}' ||
  fail "the stream did not end with its reason: $(tail -1 "$WORK/b.lines")"
echo "PASS: telemetry stream"
