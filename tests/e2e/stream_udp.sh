#!/usr/bin/env bash
# End-to-end `armctl stream` on the sim daemon: the telemetry stream as PlotJuggler's UDP Server
# receives it (one JSON object per datagram, time_s in steps of the requested rate, the requested
# columns, about duration x rate of them), the lines as they came without --udp, a refused
# subscription (exit 1 with the daemon's error), send errors counted rather than fatal, SIGTERM
# as an end, and the usage errors (exit 2).
#   bash stream_udp.sh BIN_DIR SOURCE_DIR
set -euo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"
bench_config "$WORK/sim.yaml"
stream() { "$BIN/armctl" stream --socket "$SOCK" "$@"; }

start_daemon "$WORK/sim.yaml" --telemetry "$WORK/run.csv"
# watch NAME WHAT: `armctl stream` of y1 in the background (SPID), its lines in NAME.out and its
# stderr in NAME.err, once its first frame has come (WHAT: before what, for the failure).
watch() {
  "$BIN/armctl" stream --socket "$SOCK" --columns y1 >"$WORK/$1.out" 2>"$WORK/$1.err" &
  SPID=$!
  wait_until 30 grep -qE '"type": ?"frame"' "$WORK/$1.out" || fail "no frame before $2"
}

# listen PREFIX: a UDP listener on 127.0.0.1 in the background (LPID); its port in PREFIX.port,
# each datagram as one line of PREFIX.datagrams; it ends 2 s after the last datagram (30 s if
# none comes).
listen() {
  /usr/bin/python3 - "$1" <<'PY' &
import socket, sys
prefix = sys.argv[1]
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(("127.0.0.1", 0))
s.settimeout(30)
with open(prefix + ".port.tmp", "w") as f:
    f.write(str(s.getsockname()[1]))
import os
os.rename(prefix + ".port.tmp", prefix + ".port")
with open(prefix + ".datagrams", "w") as out:
    try:
        while True:
            data = s.recv(65536)
            out.write(data.decode("utf-8", "replace").replace("\n", "\\n") + "\n")
            out.flush()
            s.settimeout(2)
    except socket.timeout:
        pass
PY
  LPID=$!
  wait_until 30 test -s "$1.port" || fail "the UDP listener did not start"
}

# PlotJuggler's feed: 2 s at 200 Hz of three columns.
listen "$WORK/pj"
port=$(cat "$WORK/pj.port")
stream --udp "127.0.0.1:$port" --columns y1,y2,ec --rate-hz 200 --duration 2 \
  >"$WORK/udp.out" 2>"$WORK/udp.err" || fail "stream --udp exited $?: $(cat "$WORK/udp.err")"
wait "$LPID" || fail "the UDP listener failed"
[ ! -s "$WORK/udp.out" ] || fail "stream --udp printed on stdout: $(head -3 "$WORK/udp.out")"
summary=$(tail -1 "$WORK/udp.err")
echo "$summary" | grep -qE '^armctl stream: frames received [0-9]+, sent [0-9]+, dropped by the daemon [0-9]+; .*; send errors 0; to udp 127\.0\.0\.1:[0-9]+; end: --duration$' ||
  fail "stream --udp summary: $(cat "$WORK/udp.err")"
/usr/bin/python3 - "$WORK/pj.datagrams" "$summary" <<'PY' || fail "the datagrams are not PlotJuggler's feed"
import json, re, sys
lines = open(sys.argv[1]).read().splitlines()
received, sent, dropped = map(int, re.search(
    r"frames received (\d+), sent (\d+), dropped by the daemon (\d+)", sys.argv[2]).groups())
objects = [json.loads(line) for line in lines]
assert all(isinstance(o, dict) for o in objects), "a datagram that is not a JSON object"
# Every datagram, event or frame, carries a numeric time_s (PlotJuggler's timestamp field).
assert all(isinstance(o.get("time_s"), (int, float)) for o in objects), "a datagram without time_s"
frames = [o for o in objects if "event" not in o]
for f in frames:
    for column in ("y1", "y2", "ec"):
        assert isinstance(f.get(column), (int, float)), (column, f)
    assert "type" not in f, f
assert len(frames) == sent == received, (len(frames), sent, received)
steps = [b["time_s"] - a["time_s"] for a, b in zip(frames, frames[1:])]
assert all(s > 0 for s in steps), "time_s does not increase"
# Steps of 1/200 s (decimation 5 x 1 ms), or a multiple of it where a frame is missing: one the
# daemon dropped for a slow reader (counted), or one whose tick the loop skipped on a loaded
# machine (its tick numbers follow the wall clock, a skipped period has no record).
assert all(abs(s / 0.005 - round(s / 0.005)) < 1e-6 for s in steps), sorted(set(steps))[:5]
assert sum(1 for s in steps if abs(s - 0.005) < 1e-9) >= 0.9 * len(steps), steps
# At most 2 s at 200 Hz of loop time (the stream starts and stops by the wall clock, which the
# loop's ticks follow; a loaded machine delivers the last ones late, so the lower bound is
# loose), and most of its frames there.
span = round((frames[-1]["time_s"] - frames[0]["time_s"]) / 0.005) + 1
assert 100 <= span <= 440, span
assert len(frames) + dropped >= 0.9 * span, (len(frames), dropped, span)
print(f"{len(frames)} frames ({dropped} dropped by the daemon) over {span} periods of 5 ms, time_s {frames[0]['time_s']:.3f} .. {frames[-1]['time_s']:.3f} s")
PY

# Without --udp: the reply and then the stream's lines, as the daemon sent them.
stream --columns state,y1 --rate-hz 100 --duration 0.5 >"$WORK/lines.out" 2>"$WORK/lines.err" ||
  fail "stream (stdout) exited $?: $(cat "$WORK/lines.err")"
/usr/bin/python3 - "$WORK/lines.out" <<'PY' || fail "stream's lines: $(head -3 "$WORK/lines.out")"
import json, sys
objects = [json.loads(line) for line in open(sys.argv[1])]
assert objects[0]["ok"] is True and objects[0]["columns"] == ["state", "y1"], objects[0]
frames = [o for o in objects[1:] if o.get("type") == "frame"]
# No count over a wall-clock window (a loaded machine delivers fewer): frames at the
# decimation, and none from beyond --duration (the loop's clock cannot run ahead of the wall).
assert frames, "no frame in 0.5 s"
assert all(f["tick"] % 10 == 0 for f in frames), "a frame off the decimation"
assert frames[-1]["time_s"] - frames[0]["time_s"] <= 0.55, "frames past --duration"
assert all(isinstance(f["state"], str) and "state_index" not in f for f in frames), frames[0]
PY
grep -qE "^armctl stream: frames received [0-9]+, sent [0-9]+, .*; to stdout; end: --duration$" \
  "$WORK/lines.err" || fail "stream (stdout) summary: $(cat "$WORK/lines.err")"

# The state as its number beside its name, for PlotJuggler to plot.
listen "$WORK/state"
stream --udp "127.0.0.1:$(cat "$WORK/state.port")" --columns state --rate-hz 50 --duration 0.5 \
  2>"$WORK/state.err" || fail "stream --columns state exited $?: $(cat "$WORK/state.err")"
wait "$LPID" || fail "the UDP listener failed"
/usr/bin/python3 - "$WORK/state.datagrams" <<'PY' || fail "state_index: $(head -3 "$WORK/state.datagrams")"
import json, sys
frames = [json.loads(line) for line in open(sys.argv[1])]
frames = [f for f in frames if "event" not in f]
assert frames, "no frames"
names = ["Ready", "Running", "Stopping", "Fault", "Approaching", "Holding", "Releasing"]
assert all(f["state_index"] == names.index(f["state"]) for f in frames), frames[0]
PY

# A refused subscription: the daemon's error, exit 1.
rc=0
stream --udp 127.0.0.1:9 --columns y1,no_such_column --duration 1 >/dev/null 2>"$WORK/refused.err" || rc=$?
[ "$rc" = 1 ] || fail "an unknown column: exit $rc, not 1: $(cat "$WORK/refused.err")"
grep -q '^armctl stream: .*no_such_column' "$WORK/refused.err" ||
  fail "the refusal does not give the daemon's error: $(cat "$WORK/refused.err")"

# Nobody listening: the port unreachable comes back as ECONNREFUSED on later sends, counted.
closed=$(/usr/bin/python3 -c 'import socket; s=socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
stream --udp "127.0.0.1:$closed" --columns y1 --rate-hz 100 --duration 0.5 2>"$WORK/closed.err" ||
  fail "stream to a closed port exited $?: $(cat "$WORK/closed.err")"
grep -qE 'send errors [1-9][0-9]* \(last: Connection refused\)' "$WORK/closed.err" ||
  fail "send errors not counted: $(cat "$WORK/closed.err")"

# SIGTERM ends the stream with its summary and exit 0.
watch term SIGTERM
kill -TERM "$SPID"
rc=0
wait "$SPID" || rc=$?
[ "$rc" = 0 ] || fail "stream after SIGTERM: exit $rc: $(cat "$WORK/term.err")"
grep -q 'end: SIGTERM$' "$WORK/term.err" || fail "SIGTERM summary: $(cat "$WORK/term.err")"

# Usage and connection errors: exit 2, one line naming the mistake.
expect_2() {
  local rc=0
  "$BIN/armctl" stream "$@" >/dev/null 2>"$WORK/usage.err" || rc=$?
  [ "$rc" = 2 ] || fail "armctl stream $*: exit $rc, not 2"
}
expect_2 --socket "$SOCK" --udp 127.0.0.1
grep -q -- "--udp: expected HOST:PORT" "$WORK/usage.err" || fail "--udp 127.0.0.1: $(cat "$WORK/usage.err")"
expect_2 --socket "$SOCK" --udp 127.0.0.1:70000
grep -q -- "--udp: the port must be" "$WORK/usage.err" || fail "--udp :70000: $(cat "$WORK/usage.err")"
expect_2 --socket "$SOCK" --udp no-such-host.invalid:9870
grep -q -- "--udp: cannot resolve no-such-host.invalid" "$WORK/usage.err" ||
  fail "--udp no-such-host.invalid: $(cat "$WORK/usage.err")"
expect_2 --socket "$SOCK" --rate-hz 0
expect_2 --socket "$SOCK" --columns y1,,y2
expect_2 --socket "$WORK/no-daemon.sock"
grep -q "cannot connect to $WORK/no-daemon.sock" "$WORK/usage.err" ||
  fail "no daemon: $(cat "$WORK/usage.err")"
kill -0 "$DPID" || fail "armctld exited during the streams"

# The daemon's stop ends a stream too: its end line (or its close), exit 0.
watch stop "the daemon's stop"
stop_daemon
rc=0
wait "$SPID" || rc=$?
[ "$rc" = 0 ] || fail "stream after the daemon's stop: exit $rc: $(cat "$WORK/stop.err")"
grep -qE "end: (the daemon's end \(.*\)|the daemon closed the connection)$" "$WORK/stop.err" ||
  fail "the daemon's stop: $(cat "$WORK/stop.err")"
echo "stream_udp: ok"
