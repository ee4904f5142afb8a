#!/usr/bin/env bash
# The e2e harness's config overlay (tests/e2e/lib/overlay.py), on config/sim.yaml: a key set by
# its dotted path changes that line only, in place, its comment kept in its column; a flow list
# over two lines becomes one; a block becomes a flow mapping; an empty value deletes the key;
# --line finds a key; and a key the file does not have fails naming it, writing nothing.
#   bash harness.sh BIN_DIR SOURCE_DIR
set -euo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"
IN=$SRC/config/sim.yaml
overlay "$IN" "$WORK/out.yaml" run.autostart=false loop.overrun_limit=1000 \
  'model.theta=[1, 2]' 'trajectory={kind: file, file: x.csv}' run.reload_on_change= \
  'controller.inverse_dynamics.Kp=[1.0, 2.0]'
python3 - "$IN" "$WORK/out.yaml" <<'PY' || fail "the overlay's output"
import difflib, sys
old, new = (open(p).read().split("\n") for p in sys.argv[1:3])
removed = [l for l in difflib.ndiff(old, new) if l.startswith("- ")]
added = [l for l in difflib.ndiff(old, new) if l.startswith("+ ")]
theta = old.index("  theta: [0.0480, 0.0037, 0.0033, 0.0161, 0.0220, 0.0162,")
assert [l[2:] for l in added] == [
    "  overrun_limit: 1000    # this many consecutive missed deadlines is a fault",
    "  autostart: false       # bench: start tracking as soon as the daemon is up",
    "  theta: [1, 2]",
    "    Kp: [1.0, 2.0]           # Kp' [1/s^2]",
    "trajectory: {kind: file, file: x.csv} # the circle (49)",
], added
assert [l[2:] for l in removed] == [
    "  overrun_limit: 3       # this many consecutive missed deadlines is a fault",
    "  autostart: true        # bench: start tracking as soon as the daemon is up",
    "  reload_on_change: false  # true: reload when this file is written (inotify); else SIGHUP or armctl reload",
    old[theta], old[theta + 1],
    "    Kp: [100.0, 100.0]       # Kp' [1/s^2]",
    "trajectory:                  # the circle (49)",
    "  centre_m: [0.1061, 0.1061]", "  radius_m: 0.05", "  speed_mps: 0.30",
], removed
# The synthetic-velocity Kp is another key of the same name: untouched.
assert "    Kp: [0.8, 0.8]           # Kp' [V s/rad]" in new
print(f"ok: {len(added)} lines set in place, {len(removed) - len(added)} gone with their values")
PY
"$BIN/armctld" --check-config "$WORK/out.yaml" >/dev/null 2>"$WORK/check" &&
  fail "a trajectory file x.csv that does not exist was accepted"
grep -q "x.csv" "$WORK/check" || fail "the overlaid trajectory was not the one read: $(cat "$WORK/check")"

line=$(python3 "$E2E_LIB/overlay.py" --line "$IN" controller.synthetic_velocity.Ki)
[ "$(sed -n "${line}p" "$IN")" = "    Ki: [8.0, 8.0]           # Ki' [V/rad]" ] || fail "--line: line $line"

rc=0
python3 "$E2E_LIB/overlay.py" "$IN" "$WORK/none.yaml" run.autostart=false plant.theta=1 \
  2>"$WORK/err.txt" || rc=$?
[ "$rc" = 2 ] || fail "a missing key: exit $rc, expected 2"
[ "$(cat "$WORK/err.txt")" = "overlay: $IN has no key plant.theta" ] || fail "a missing key: $(cat "$WORK/err.txt")"
[ ! -e "$WORK/none.yaml" ] || fail "a missing key still wrote the output"
echo "harness: ok"
