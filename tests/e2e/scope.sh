#!/usr/bin/env bash
# End-to-end `armctl scope`: the page in a real headless Chromium (CDP) against the sim daemon,
# and the control endpoints refused without the token, from a foreign Origin or Host
# (lib/scope_page.py has the checks). The screenshot is kept: BIN_DIR/artifacts/scope.png.
#   bash scope.sh BIN_DIR SOURCE_DIR
# ctest-timeout: 600
set -euo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"
# Debian's interpreter: python3-websocket is installed for it (a python3 on PATH may be another).
PY=/usr/bin/python3
[ -x /usr/bin/chromium ] || { echo "skip: no /usr/bin/chromium (apt install chromium)"; exit 77; }
"$PY" -c "import websocket" 2>/dev/null || { echo "skip: no python3-websocket"; exit 77; }
[ -r /usr/share/javascript/dygraphs/dygraph.min.js ] || { echo "skip: no libjs-dygraphs"; exit 77; }

# The config in a directory of its own: applied gains are written beside it.
mkdir "$WORK/etc"
bench_config "$WORK/etc/sim.yaml"
start_daemon "$WORK/etc/sim.yaml"
# check_reconnect kills this daemon and runs its own; cleanup's kill of DPID is then a no-op.
DPID=$DPID "$PY" "$SRC/tests/e2e/lib/scope_page.py" "$BIN" "$SOCK" "$WORK/etc/sim.yaml" "$WORK" \
  "$BIN/artifacts/scope.png" || fail "armctl scope: $(tail -20 "$WORK/scope.err" 2>/dev/null)"
echo "artifact: $BIN/artifacts/scope.png"
