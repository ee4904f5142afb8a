#!/usr/bin/env bash
# End-to-end gain limits and the start offset on the running sim daemon: a live reload of
# Kp = Ki = 1e6 while Running is refused even with --force, naming the gains and their range,
# and the running gains are kept; an in-range gain the 1 kHz loop cannot run stably is refused
# naming its bound; a tenfold step is refused while Running and applied with --force; and with
# run.approach: none a start far from the trajectory's start is refused naming the distance.
#   bash gain_limits.sh BIN_DIR SOURCE_DIR
set -euo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"
bench_config "$WORK/original.yaml"
start_daemon "$WORK/original.yaml"
wait_until 60 status_is 's["state"] == "Running" and s["t_s"] >= 0.5' || fail "not Running"
gains() { field '["gains"]'; }
before=$(gains)

# 1. The typo: 1e6 for both, forced. Refused by the range, the gains in force kept.
overlay "$WORK/original.yaml" "$WORK/million.yaml" 'controller.synthetic_velocity.Kp=[1e6, 1e6]' 'controller.synthetic_velocity.Ki=[1e6, 1e6]'
if "$BIN/armctl" reload --force "$WORK/million.yaml" --socket "$SOCK" 2>"$WORK/million.txt"; then
  fail "Kp = Ki = 1e6 accepted while Running"
fi
grep -q "controller.synthetic_velocity.Kp: expected 2 positive numbers up to 100 \[V s/rad\], got" \
  "$WORK/million.txt" || fail "no Kp range error: $(cat "$WORK/million.txt")"
grep -q "controller.synthetic_velocity.Ki: expected 2 positive numbers up to 10000" \
  "$WORK/million.txt" || fail "no Ki range error: $(cat "$WORK/million.txt")"
[ "$(gains)" = "$before" ] || fail "gains changed: $before -> $(gains)"
[ "$(field '["config_version"]')" = 1 ] || fail "config_version changed"
[ "$(field '["state"]')" = Running ] || fail "not Running after the refusal: $(field '["state"]')"

# 2. In range but unstable at 1 kHz, forced: refused naming the gain, its value and the bound.
overlay "$WORK/original.yaml" "$WORK/unstable.yaml" 'controller.synthetic_velocity.Kp=[0.8, 80]'
if "$BIN/armctl" reload --force "$WORK/unstable.yaml" --socket "$SOCK" 2>"$WORK/unstable.txt"; then
  fail "an unstable Kp accepted"
fi
grep -Eq "controller.synthetic_velocity.Kp: joint 2: 80 V s/rad makes the loop unstable .* must stay below [0-9.]+ V s/rad" \
  "$WORK/unstable.txt" || fail "unstable Kp: $(cat "$WORK/unstable.txt")"
[ "$(gains)" = "$before" ] || fail "gains changed by the unstable reload"

# 3. A tenfold step while Running: refused without --force, applied with it.
overlay "$WORK/original.yaml" "$WORK/tenfold.yaml" 'controller.synthetic_velocity.Kp=[8.0, 0.8]'
if "$BIN/armctl" reload "$WORK/tenfold.yaml" --socket "$SOCK" 2>"$WORK/step.txt"; then
  fail "a tenfold step accepted while Running"
fi
grep -q "controller.synthetic_velocity.Kp joint 1: 0.8 -> 8 V s/rad is a step of 10x, over limits.max_gain_step_factor = 4" \
  "$WORK/step.txt" || fail "step refusal: $(cat "$WORK/step.txt")"
[ "$(gains)" = "$before" ] || fail "gains changed by the refused step"
out=$("$BIN/armctl" reload --force "$WORK/tenfold.yaml" --socket "$SOCK") || fail "forced step refused: $out"
[ "$(field '["gains"]["Kp"]')" = "[8.0, 0.8]" ] || fail "forced Kp not in force: $(gains)"
[ "$(field '["state"]')" = Running ] || fail "not Running after the forced step"
stop_daemon

# 4. run.approach: none with the default 5 mm: the paper's q(0) is 160 mm off the circle's start.
overlay "$WORK/original.yaml" "$WORK/offset.yaml" run.autostart=false run.max_start_offset_m=
DAEMON_OUT=$WORK/out2 start_daemon "$WORK/offset.yaml"
if "$BIN/armctl" start --socket "$SOCK" 2>"$WORK/start.txt"; then fail "a start 160 mm off accepted"; fi
grep -Eq "start refused: the tip is 160\.[0-9] mm from the trajectory's start, over run.max_start_offset_m = 5\.0 mm .*run.approach: smooth" \
  "$WORK/start.txt" || fail "offset refusal: $(cat "$WORK/start.txt")"
[ "$(field '["state"]')" = Ready ] || fail "not Ready after the refused start"
stop_daemon 0 offset
echo "gain_limits: ok"
