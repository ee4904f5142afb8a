# shellcheck shell=bash
# The end-to-end scripts' harness. Source it after setting BIN (the built programs) and SRC (the
# source tree):
#   . "$SRC/tests/e2e/lib/daemon.sh"
# It gives WORK (a scratch directory, removed at exit, and the daemon in DPID killed), SOCK,
# E2E_LIB (this folder, also on PYTHONPATH for armctl_socket.py and telemetry.py) and the
# helpers below. (In lib/, so that CTest does not take it for a test.)
#
# The one rule for failures in every e2e script: `fail MESSAGE` ends the script at once with
# exit status 1, saying what failed and showing the end of the daemon's log. A check after a
# failed one would run on a state the failure left behind and say nothing about the code.
E2E_LIB=$SRC/tests/e2e/lib
export PYTHONPATH=$E2E_LIB${PYTHONPATH:+:$PYTHONPATH}
export PYTHONDONTWRITEBYTECODE=1  # no tests/e2e/lib/__pycache__ in the source tree
WORK=$(mktemp -d)
DPID=
SOCK=$WORK/armctl.sock
# The daemon's stdout and stderr (the log); a script may point DAEMON_OUT elsewhere.
DAEMON_OUT=$WORK/out
DAEMON_LOG=$WORK/err
cleanup() {
  [ -n "$DPID" ] && kill -9 "$DPID" 2>/dev/null || true
  rm -rf "$WORK"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*" >&2
  if [ -s "$DAEMON_LOG" ]; then
    echo "--- daemon stderr" >&2
    tail -30 "$DAEMON_LOG" >&2
  fi
  exit 1
}
# overlay IN OUT KEY=VALUE...: IN with the keys (dotted paths) set, comments and layout kept;
# fails naming a key IN does not have (lib/overlay.py).
overlay() {
  python3 "$E2E_LIB/overlay.py" "$@" || fail "could not write $2 from $1"
}
# bench_config OUT [KEY=VALUE...]: config/sim.yaml with its socket at $SOCK and the overrun and
# stall limits raised, and the keys given set: the machines that run the tests are shared and
# noisy, and a burst of overruns must not fault a test that is not about timing (timing is
# measured by scripts/latency-vs-cyclictest).
bench_config() {
  local out=$1
  shift
  overlay "$SRC/config/sim.yaml" "$out" socket.path="$SOCK" loop.overrun_limit=1000 \
    loop.stall_limit_ms=1000 "$@"
}
# launch_daemon CONFIG [ARGS...]: armctld in the background (DPID), its output in DAEMON_OUT and
# DAEMON_LOG; the words of the array DAEMON_LAUNCHER, if set, run it (e.g. taskset -c 0).
launch_daemon() {
  local cfg=$1
  shift
  ${DAEMON_LAUNCHER+"${DAEMON_LAUNCHER[@]}"} "$BIN/armctld" --config "$cfg" "$@" \
    >"$DAEMON_OUT" 2>"$DAEMON_LOG" &
  DPID=$!
}
# start_daemon CONFIG [ARGS...]: launch_daemon, then waits until it answers on $SOCK.
start_daemon() {
  launch_daemon "$@"
  wait_until 60 answering || fail "armctld did not answer on $SOCK"
}
# reap_daemon EXPECTED [WHAT]: waits for the daemon to exit and fails unless its exit status is
# EXPECTED; WHAT names the run in the message.
reap_daemon() {
  local rc=0
  wait "$DPID" || rc=$?
  DPID=
  [ "$rc" = "$1" ] || fail "armctld${2:+ ($2)} exited $rc, expected $1"
}
# stop_daemon [EXPECTED [WHAT]]: SIGTERM (the safe stop), then reap_daemon (EXPECTED 0 if not
# given).
stop_daemon() {
  kill -TERM "$DPID"
  reap_daemon "${1:-0}" "${2:-}"
}
# ctl ARGS...: armctl ARGS on the daemon's socket.
ctl() { "$BIN/armctl" "$@" --socket "$SOCK"; }
. "$E2E_LIB/wait.sh"
# status_is PYEXPR: the daemon's status `s` satisfies the Python expression.
status_is() {
  "$BIN/armctl" status --json --socket "$SOCK" 2>/dev/null |
    python3 -c "import json,sys; s=json.load(sys.stdin); sys.exit(0 if ($1) else 1)" 2>/dev/null
}
# field PYINDEX: one value of the status, e.g. field '["state"]'.
field() { "$BIN/armctl" status --json --socket "$SOCK" | python3 -c "import json,sys; print(json.load(sys.stdin)$1)"; }
# answering: the daemon answers on its socket (fails at once if it has exited).
answering() {
  kill -0 "$DPID" 2>/dev/null || fail "armctld exited before it answered on $SOCK"
  [ -S "$SOCK" ] && "$BIN/armctl" status --socket "$SOCK" >/dev/null 2>&1
}
# logged PATTERN: the daemon's log has a line matching PATTERN within 30 s (its logger is
# asynchronous, on a thread a loaded machine may run late).
logged() { wait_until 30 grep -q -- "$1" "$DAEMON_LOG"; }
# why: the fault and what the daemon logged about it, for a failure's message.
why() { echo "fault $(field '["fault"]'); daemon: $(grep -m3 -E 'FAULT|error' "$DAEMON_LOG" | tr '\n' ' ')"; }
