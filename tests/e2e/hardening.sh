#!/usr/bin/env bash
# End-to-end: what an adversarial test of the daemon found, each class checked on the
# built armctld as a careless or hostile user would meet it: special files given as configs,
# reload files the client may not read, idle and flooding clients, telemetry to a FIFO, the
# socket's mode under umask 0, a second daemon, a file at socket.path, pipelined commands,
# log injection, a SIGHUP storm, a crash mid-motion. Each check fails without its defence.
#   bash hardening.sh BIN_DIR SOURCE_DIR
# ctest-timeout: 900
set -euo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"
chmod 755 "$WORK"  # the unprivileged client below must reach the socket
bench_config "$WORK/sim.yaml"
# start CONFIG [ARGS...]: armctld in the background, waited for until it answers (60 s).
start() {
  local cfg=$1
  shift
  start_daemon "$cfg" --telemetry /dev/null "$@"
}
wait_state() {  # wait_state STATE: up to 30 s
  for _ in $(seq 300); do [ "$(field '["state"]')" = "$1" ] && return 0; sleep 0.1; done
  fail "state is $(field '["state"]'), expected $1"
}

# ---- 1. special files never block: as a config, a reload, for simulate ---------------------
mkfifo "$WORK/fifo.yaml"
out=$(timeout 10 "$BIN/armctld" --check-config "$WORK/fifo.yaml" 2>&1) && fail "check-config of a FIFO passed"
[ $? -ne 124 ] || fail "check-config of a FIFO hung"
grep -q "config file is a FIFO, not a regular file" <<<"$out" || fail "check-config FIFO: $out"
out=$(timeout 10 "$BIN/armctl" simulate --config "$WORK/fifo.yaml" 2>&1) && fail "simulate of a FIFO passed"
grep -q "is a FIFO" <<<"$out" || fail "simulate FIFO: $out"
out=$(timeout 10 "$BIN/armctld" --check-config "$WORK" 2>&1) && fail "check-config of a directory passed"
grep -q "config file is a directory, not a regular file" <<<"$out" || fail "check-config directory: $out"

start "$WORK/sim.yaml"
wait_state Running
for special in "$WORK/fifo.yaml" /dev/zero; do
  out=$(timeout 10 "$BIN/armctl" reload "$special" --socket "$SOCK" 2>&1) && fail "reload of $special applied"
  grep -qE "is a (FIFO|character device), not a regular file" <<<"$out" || fail "reload $special: $out"
done
[ "$(field '["state"]')" = Running ] || fail "a refused reload changed the state"
echo "ok: special files refused without blocking"

# ---- 2. a reload never discloses a file its sender could not read ------------------------------
printf 'root:$6$SECRETHASH:19000:0:99999:7:::\n' >"$WORK/shadow"
chmod 600 "$WORK/shadow"
# (The slow circle, as below: the stop in section 3 must end in Ready, not in a coasting Fault.)
overlay "$WORK/sim.yaml" "$WORK/open.yaml" 'socket.mode="0666"' trajectory.speed_mps=0.05
stop_daemon
start "$WORK/open.yaml"
# The client runs as nobody from a copy in $WORK: the build tree's directories may be closed to
# other users.
cp "$BIN/armctl" "$WORK/armctl-client"
chmod 755 "$WORK/armctl-client"
out=$(setpriv --reuid=nobody --regid=nogroup --clear-groups "$WORK/armctl-client" reload "$WORK/shadow" \
  --socket "$SOCK" 2>&1) && fail "an unprivileged client's reload of a root-only file applied"
grep -q "SECRET" <<<"$out" && fail "the reply disclosed the file: $out"
grep -q "may not read this file; nothing was read" <<<"$out" || fail "unprivileged reload: $out"
# The same file by root (who could read it anyway) is read and refused as a config.
out=$(ctl reload "$WORK/shadow" 2>&1) && fail "the shadow file applied as a config"
grep -q "unknown key\|expected" <<<"$out" || fail "root reload: $out"
# A configuration the client may read that names, as its trajectory file, one it may not: the
# trajectory file is checked against the client too, before it is read.
overlay "$WORK/open.yaml" "$WORK/traj-secret.yaml" "trajectory={kind: file, file: $WORK/shadow}"
chmod 644 "$WORK/traj-secret.yaml"
out=$(setpriv --reuid=nobody --regid=nogroup --clear-groups "$WORK/armctl-client" reload \
  "$WORK/traj-secret.yaml" --socket "$SOCK" 2>&1) && fail "a trajectory file the client cannot read applied"
grep -q "SECRET" <<<"$out" && fail "the reply disclosed the trajectory file: $out"
grep -q "may not read" <<<"$out" || fail "unprivileged reload naming a root-only trajectory file: $out"
echo "ok: reload of a file the client cannot read is refused unread (a trajectory file too)"

# ---- 3. idle clients cannot lock stop out; a flood does not delay it -----------------------------
python3 - "$SOCK" "$SOCK.flood.json" <<'PY' || fail "flood"
import json, sys, time
import armctl_socket
path = sys.argv[1]
conn = lambda: armctl_socket.connect(path, timeout=None)
idle = [conn() for _ in range(40)]  # more than the daemon's 32
time.sleep(0.3)
# A pipelined flood of reloads of the daemon's own file in one write, and 20 clients that send
# 3000 status requests each and read nothing.
flood = armctl_socket.flood(path, b'{"cmd":"reload"}\n', 3855)
deaf = [armctl_socket.flood(path, b'{"cmd":"status"}\n', 3000) for _ in range(20)]
time.sleep(0.2)
c = conn()
t0 = time.monotonic()
c.sendall(b'{"cmd":"stop"}\n')
c.settimeout(30)
reply = armctl_socket.read_lines(c)
dt = time.monotonic() - t0
json.dump({"stop_reply_s": dt, "reply": reply.decode()}, open(sys.argv[2], "w"))
print(f"stop answered in {dt * 1e3:.1f} ms under 40 idle clients, 3855 pipelined reloads, "
      f"20 non-reading status floods")
assert b'"ok":true' in reply, reply
# The machine may be loaded: the bound is far above the 50 ms measured by scripts/control-flood
# and far below the 13 s the old supervisor took.
assert dt < 3.0, dt
PY
wait_state Holding  # stop: the controlled stop, then Holding (release would ramp to 0 V)
echo "ok: stop reaches the daemon through idle and flooding clients"
# SIGTERM under the same load: the daemon begins its safe stop within a wake-up and exits after
# the controlled stop (run.stop_time_s 0.5 s), the ramp (run.stop_ramp_s 0.05 s) and the
# telemetry flush.
stop_daemon  # (after a stop at 0.3 m/s the unpowered arm may coast into a Fault: start anew)
start "$WORK/sim.yaml"
wait_state Running
python3 - "$SOCK" "$DPID" <<'PY' || fail "SIGTERM under a flood"
import os, signal, sys, time
import armctl_socket
path, pid = sys.argv[1], int(sys.argv[2])
held = [armctl_socket.connect(path, blocking=False) for _ in range(30)]
flood = armctl_socket.flood(path, b'{"cmd":"reload"}\n', 3855)
held += [armctl_socket.flood(path, b'{"cmd":"status"}\n', 3000) for _ in range(20)]
time.sleep(0.2)
t0 = time.monotonic()
os.kill(pid, signal.SIGTERM)
def running():
    # The shell may reap the exited daemon at any moment: a vanished /proc entry is an exit too.
    try:
        return open(f"/proc/{pid}/stat").read().split()[2] != "Z"
    except (FileNotFoundError, ProcessLookupError):
        return False
while running():
    if time.monotonic() - t0 > 30:
        sys.exit("armctld still running 30 s after SIGTERM under the flood")
    time.sleep(0.005)
dt = time.monotonic() - t0
print(f"SIGTERM to exit under the flood: {dt * 1e3:.0f} ms (of which the controlled stop and "
      f"the ramp are 550 ms)")
assert dt < 5.0, dt
PY
reap_daemon 0 "SIGTERM under the flood"
grep -q "Terminated: stopping safely" "$WORK/err" || fail "SIGTERM not logged"

# ---- 4. requests take effect in the order sent ---------------------------------------------------
# The slow circle: after a stop the unpowered arm coasts, and from the 0.3 m/s circle it can
# coast into the workspace limit (a Fault in Ready); at 0.05 m/s it comes to rest inside.
overlay "$WORK/sim.yaml" "$WORK/manual.yaml" run.autostart=false trajectory.speed_mps=0.05
start "$WORK/manual.yaml"
replies=$(python3 - "$SOCK" <<'PY'
import sys
import armctl_socket
s = armctl_socket.connect(sys.argv[1], timeout=30)
s.sendall(b'{"cmd":"start"}\n{"cmd":"stop"}\n')
print(armctl_socket.read_lines(s, 2).decode(), end="")
PY
)
[ "$(grep -c '"ok":true' <<<"$replies")" = 2 ] || fail "start+stop in one write: $replies"
for _ in $(seq 100); do
  st=$(field '["state"]')
  [ "$st" = Holding ] && break
  [ "$st" = Running ] && fail "the arm kept running after start+stop in one write"
  sleep 0.05
done
[ "$st" = Holding ] || fail "after start+stop in one write the state is $st, not Holding"
echo "ok: start then stop in one write stops the arm (Holding)"

# ---- 5. reload of another file: it becomes the daemon's file ------------------------------------
cp "$WORK/manual.yaml" "$WORK/other.yaml"
ctl reload "$WORK/other.yaml" >/dev/null || fail "reload of other.yaml"
[ "$(field '["config_file"]')" = "$WORK/other.yaml" ] || fail "config_file is not other.yaml"
[ "$(field '["started_config_file"]')" = "$WORK/manual.yaml" ] || fail "started_config_file"
logged "config file is now $WORK/other.yaml" || fail "the switch of file is not logged"
echo "ok: a reload of another file is logged and shown"

# ---- 6. log injection -------------------------------------------------------------------------
evil="$WORK/x
FAULT: forged line"
echo "not: [a config" >"$evil"
ctl reload "$evil" >/dev/null 2>&1 && fail "the malformed file applied"
sleep 0.5
grep -q "^FAULT: forged line" "$WORK/err" && fail "a newline in a path forged a log line"
grep -q 'x\\nFAULT: forged line' "$WORK/err" || fail "the path was not logged escaped"
echo "ok: control characters are escaped in the log"

# ---- 7. a SIGHUP storm coalesces and does not starve the socket ------------------------------------
before=$(grep -c "SIGHUP: reloading" "$WORK/err" || true)
python3 - "$DPID" "$SOCK" <<'PY' || fail "SIGHUP storm"
import os, signal, sys, time
import armctl_socket
pid, path = int(sys.argv[1]), sys.argv[2]
t_end = time.monotonic() + 1.0
slowest = 0.0
while time.monotonic() < t_end:
    for _ in range(5):
        os.kill(pid, signal.SIGHUP)
    t0 = time.monotonic()
    armctl_socket.ask_raw(path, b'{"cmd":"status"}', timeout=10)
    slowest = max(slowest, time.monotonic() - t0)
print(f"status under a SIGHUP storm: slowest reply {slowest * 1e3:.1f} ms")
assert slowest < 3.0, slowest
PY
echo "ok: SIGHUP storm"
stop_daemon

# ---- 8. the socket is never more open than its mode, whatever the umask ------------------------
for i in 1 2 3 4 5; do
  (umask 000 && exec "$BIN/armctld" --config "$WORK/manual.yaml" --telemetry /dev/null \
    >"$WORK/out" 2>"$WORK/err") &
  DPID=$!
  # An unprivileged racer tries to connect from the moment the daemon starts.
  won=$(setpriv --reuid=nobody --regid=nogroup --clear-groups /usr/bin/python3 - "$SOCK" <<'PY'
import socket, sys, time
end = time.monotonic() + 3.0
while time.monotonic() < end:
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        s.connect(sys.argv[1])
        print("connected")
        break
    except OSError:
        pass
    finally:
        s.close()
PY
  )
  [ -z "$won" ] || fail "start $i under umask 0: an unprivileged process connected"
  [ "$(stat -c %a "$SOCK")" = 660 ] || fail "socket mode $(stat -c %a "$SOCK") under umask 0"
  stop_daemon
done
echo "ok: under umask 0 no unprivileged process connected in 5 starts"

# ---- 9. one daemon per socket; nothing but a stale socket is replaced -------------------------
start "$WORK/manual.yaml"
rm -f "$SOCK"
out=$(timeout 20 "$BIN/armctld" --config "$WORK/manual.yaml" --telemetry /dev/null 2>&1) &&
  fail "a second daemon started"
grep -q "another armctld (PID $DPID) is running" <<<"$out" || fail "second daemon: $out"
stop_daemon
echo "notes" >"$SOCK"
out=$(timeout 20 "$BIN/armctld" --config "$WORK/manual.yaml" --telemetry /dev/null 2>&1) &&
  fail "a daemon started over a regular file at socket.path"
grep -q "is a regular file, not a socket; refusing to replace it" <<<"$out" || fail "file at socket: $out"
[ "$(cat "$SOCK")" = notes ] || fail "the file at socket.path was changed"
rm -f "$SOCK"
echo "ok: single instance, and a file at socket.path is kept"

# ---- 10. telemetry to a FIFO never hangs the daemon ---------------------------------------------
mkfifo "$WORK/tel.fifo"
rc=0
out=$(timeout 20 "$BIN/armctld" --config "$WORK/manual.yaml" --telemetry "$WORK/tel.fifo" 2>&1) || rc=$?
[ "$rc" = 2 ] || fail "telemetry FIFO with no reader: exit $rc (124: hung)"
grep -q "telemetry path is a FIFO with no reader" <<<"$out" || fail "FIFO no reader: $out"
exec 7<>"$WORK/tel.fifo"  # a reader that never reads
start_daemon "$WORK/sim.yaml" --telemetry "$WORK/tel.fifo"
sleep 2  # the pipe (64 KiB) is full after a fraction of a second
dropped=$(field '["telemetry_sink_dropped"]')
[ "$dropped" -gt 0 ] || fail "a full pipe dropped no rows ($dropped)"
t0=$(date +%s.%N)
stop_daemon
t1=$(date +%s.%N)
exec 7<&-
python3 -c "import sys; t=float(sys.argv[2])-float(sys.argv[1]); print(f'SIGTERM to exit with a full pipe: {t:.2f} s'); assert t < 10" "$t0" "$t1" ||
  fail "SIGTERM took too long with a full telemetry pipe"
echo "ok: telemetry to a FIFO: refused without a reader, rows dropped with a stuck one"

# ---- 11. the telemetry path never clobbers a file that is not telemetry; summary errors -----
cp "$WORK/manual.yaml" "$WORK/keep.yaml"
rc=0
out=$(timeout 20 "$BIN/armctld" --config "$WORK/manual.yaml" --telemetry "$WORK/keep.yaml" 2>&1) || rc=$?
[ "$rc" = 2 ] || fail "--telemetry at a config file: exit $rc"
grep -q "is not armctl telemetry" <<<"$out" || fail "--telemetry at config: $out"
cmp -s "$WORK/manual.yaml" "$WORK/keep.yaml" || fail "the config file was changed"
[ ! -e "$WORK/keep.yaml.1" ] || fail "the config file was moved aside"
rc=0
timeout 60 "$BIN/armctld" --config "$WORK/sim.yaml" --telemetry /dev/null --duration 0.2 \
  --summary /dev/full >/dev/null 2>"$WORK/err" || rc=$?
[ "$rc" = 1 ] || fail "--summary /dev/full: exit $rc"
grep -q -- "--summary /dev/full: cannot write: No space left on device" "$WORK/err" ||
  fail "--summary failure not named"
echo "ok: telemetry never overwrites a config; a failed summary fails the run"

# ---- 12. a crash mid-motion writes 0 V first ----------------------------------------------------
start "$WORK/sim.yaml"
wait_state Running
kill -SEGV "$DPID"
reap_daemon 139 "SIGSEGV, re-raised"
grep -q "armctld: fatal signal 11 (SEGV): outputs written to 0 V, amplifier disabled" "$WORK/err" ||
  fail "the last resort did not run"
[ ! -e "$SOCK" ] || fail "the socket file was left behind"
echo "ok: SIGSEGV mid-motion: 0 V written, socket removed, signal re-raised"
echo "hardening: ok"
