# Shared by the end-to-end scripts that run armctld on the simulated rig. Source it after
# setting BIN (the built programs) and SRC (the source tree):
#   . "$SRC/tests/e2e/lib/daemon.sh"
# It gives WORK (a scratch directory, removed at exit, and the daemon in DPID killed), SOCK,
# and the helpers below. (In lib/, so that CTest does not take it for a test.)
WORK=$(mktemp -d)
DPID=
SOCK=$WORK/armctl.sock
cleanup() {
  [ -n "$DPID" ] && kill -9 "$DPID" 2>/dev/null || true
  rm -rf "$WORK"
}
trap cleanup EXIT
# fail MESSAGE: says what failed and the end of the daemon's log ($WORK/err), then exits 1.
fail() {
  echo "FAIL: $*" >&2
  echo "--- daemon stderr" >&2
  tail -30 "$WORK/err" >&2 || true
  exit 1
}
# bench_config OUT: config/sim.yaml with its socket at $SOCK and the overrun and stall limits
# raised: the machines that run the tests are shared and noisy, and a burst of overruns must not
# fault a test that is not about timing (timing is measured by scripts/latency-vs-cyclictest).
bench_config() {
  sed -e "s#^  path: /tmp/armctl-sim.sock#  path: $SOCK#" -e "s/^  overrun_limit: 3 /  overrun_limit: 1000 /" \
    -e "s/^  stall_limit_ms: 20 /  stall_limit_ms: 1000 /" "$SRC/config/sim.yaml" >"$1"
  grep -q "$SOCK" "$1" || fail "could not point the config at $SOCK"
  grep -q "^  stall_limit_ms: 1000 " "$1" || fail "could not raise loop.stall_limit_ms"
}
# Every wait is for a condition, with a deadline generous enough for a sanitizer build on a
# loaded machine (it only runs out when something is wrong).
# wait_until SECONDS CMD...: true once CMD succeeds, false if SECONDS pass first.
wait_until() {
  local deadline=$((SECONDS + $1))
  shift
  until "$@"; do
    ((SECONDS < deadline)) || return 1
    sleep 0.05
  done
}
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
