#!/usr/bin/env bash
# End-to-end `armctl scope` against slow connections (loopback only): 40 connections that
# send a header line every half second and never end their head, and one that sends header
# lines without end, keep neither the page's stop nor a status out, and the one is cut off at
# the head's bound instead of growing the scope (lib/scope_slow.py has the checks).
#   bash scope_slow.sh BIN_DIR SOURCE_DIR
set -euo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"

bench_config "$WORK/sim.yaml"
start_daemon "$WORK/sim.yaml"
wait_until 60 status_is 's["state"] == "Running"' || fail "the daemon is not Running"
python3 "$SRC/tests/e2e/lib/scope_slow.py" "$BIN" "$SOCK" "$WORK" ||
  fail "armctl scope: $(tail -20 "$WORK/scope.err" 2>/dev/null)"
