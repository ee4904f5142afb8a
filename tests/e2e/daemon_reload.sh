#!/usr/bin/env bash
# End-to-end live reload on the running sim daemon: a good file takes effect at a reported tick
# (and shows in the telemetry there), a bad file or a restart-only change changes nothing,
# SIGHUP reloads, and 100 alternating reloads leave the loop running with no drops.
#   bash daemon_reload.sh BIN_DIR SOURCE_DIR
# ctest-timeout: 900
# (for a hang only: a sanitizer build on a slow, loaded machine can approach the default 300 s)
set -euo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"
CFG=$WORK/sim.yaml
bench_config "$CFG"
cp "$CFG" "$WORK/original.yaml"
start_daemon "$CFG" --telemetry "$WORK/run.csv" --summary "$WORK/summary.json"
# Tracking for more than a second (the reload's step is compared with the second before it).
wait_until 60 status_is 's["state"] not in ("Ready", "Running") or s["t_s"] >= 2.5' ||
  fail "not 2.5 s into the run"
# configuration: the hash, version and gains in force, which a refused reload must keep.
configuration() { ctl status --json | python3 -c 'import json,sys; s=json.load(sys.stdin); print(s["config_hash"], s["config_version"], s["gains"])'; }
hash0=$(field '["config_hash"]')

# 1. A valid file with new Ko and Ki'.
overlay "$WORK/original.yaml" "$CFG" 'controller.synthetic_velocity.Ki=[12.0, 12.0]' 'controller.synthetic_velocity.Ko=[10.0, 8.0]'
out=$("$BIN/armctl" reload --socket "$SOCK") || fail "valid reload refused: $out"
echo "$out" | grep -Eq '^applied config [0-9a-f]{16} at tick [0-9]+$' || fail "reload said: $out"
hash1=$(echo "$out" | awk '{print $3}')
tick1=$(echo "$out" | awk '{print $6}')
[ "$hash1" != "$hash0" ] || fail "hash did not change"
[ "$(field '["config_hash"]')" = "$hash1" ] || fail "status shows another hash"
[ "$(field '["config_version"]')" = 2 ] || fail "config_version is not 2"
[ "$(field '["gains"]["Ki"]')" = "[12.0, 12.0]" ] || fail "Ki not in force: $(field '["gains"]')"
[ "$(field '["gains"]["Ko"]')" = "[10.0, 8.0]" ] || fail "Ko not in force"

# 2. An invalid file: every error reported, nothing changes.
overlay "$WORK/original.yaml" "$CFG" 'controller.synthetic_velocity.Kp=[-1, 0.8]' trajectory.radius_m=fifty
before=$(configuration)
state_before=$(field '["state"]')
if "$BIN/armctl" reload --socket "$SOCK" 2>"$WORK/bad.txt"; then fail "invalid reload accepted"; fi
grep -q "sim.yaml:[0-9]*:[0-9]*: controller.synthetic_velocity.Kp: expected 2 positive numbers" "$WORK/bad.txt" \
  || fail "no Kp error with file:line:col: $(cat "$WORK/bad.txt")"
grep -q "trajectory.radius_m" "$WORK/bad.txt" || fail "the second error was not reported"
after=$(configuration)
[ "$before" = "$after" ] || fail "invalid reload changed something: $before -> $after"
# The state the refused reload found is the state it leaves (Running on a calm machine; a slow
# sanitizer build can have faulted on its own before, as a stall lets the held voltage carry the
# simulated arm past a limit, which no reload causes or cures).
st=$(field '["state"]')
[ "$st" = "$state_before" ] ||
  fail "state changed after an invalid reload: $state_before -> $st, fault $(field '["fault"]'), t_s $(field '["t_s"]')"

# 3. A restart-only key: rejected, naming the key.
overlay "$WORK/original.yaml" "$CFG" loop.period_s=0.002
if "$BIN/armctl" reload --socket "$SOCK" 2>"$WORK/restart.txt"; then fail "period change accepted"; fi
grep -q "loop.period_s differs and needs a restart" "$WORK/restart.txt" || fail "$(cat "$WORK/restart.txt")"
after=$(configuration)
[ "$before" = "$after" ] || fail "restart-only change changed something"

# 4. SIGHUP reloads the daemon's own file.
overlay "$WORK/original.yaml" "$CFG" 'controller.synthetic_velocity.Ki=[10.0, 10.0]'
kill -HUP "$DPID"
wait_until 30 status_is 's["config_version"] == 3' || fail "SIGHUP did not reload"
[ "$(field '["gains"]["Ki"]')" = "[10.0, 10.0]" ] || fail "SIGHUP gains not in force"

# 5. 100 reloads, valid and invalid alternating.
cp "$WORK/original.yaml" "$WORK/good.yaml"
overlay "$WORK/original.yaml" "$WORK/bad.yaml" 'controller.synthetic_velocity.Ki=[8.0, -8.0]'
drops0=$(field '["telemetry_dropped"]')
# reload_good FILE: a valid reload, applied. The daemon waits 100 periods for the loop to take it;
# on a loaded machine the loop can miss that ("did not take the new configuration in time; it
# will when it next ticks": applied, later) and the next reload is then answered "still being
# applied; try again" (documented answers: retried, as a client does).
reload_good() {
  local out
  for _ in $(seq 100); do
    out=$("$BIN/armctl" reload "$1" --socket "$SOCK" 2>&1) && return 0
    case "$out" in
      *"in time; it will when it next ticks"*) return 0 ;;
      *"try again"*) sleep 0.1 ;;
      *) echo "$out" >&2; return 1 ;;
    esac
  done
  return 1
}
ok=0 refused=0
for i in $(seq 50); do
  if reload_good "$WORK/good.yaml"; then ok=$((ok + 1)); fi
  if ! "$BIN/armctl" reload "$WORK/bad.yaml" --socket "$SOCK" 2>/dev/null; then refused=$((refused + 1)); fi
done
[ "$ok" = 50 ] && [ "$refused" = 50 ] || fail "100 reloads: $ok applied, $refused refused"
wait_until 30 status_is 's["config_version"] == 53' ||
  fail "version after 50 good reloads is $(field '["config_version"]')"
[ "$(field '["state"]')" = Running ] || fail "not Running after the reload storm"
[ "$(field '["telemetry_dropped"]')" = "$drops0" ] || fail "telemetry dropped during reloads"
# None: a sanitizer build, where the sanitizer owns malloc and nothing is counted.
case "$(field '["loop_allocations"]')" in 0 | None) ;; *) fail "the loop allocated" ;; esac

stop_daemon
python3 - "$WORK/run.csv" "$tick1" <<'PY' || fail "telemetry does not mark the reload"
import sys
import telemetry
tick = int(sys.argv[2])
rows = {int(r["tick"]): r for r in telemetry.rows(sys.argv[1])}
r = rows[tick]
assert r["config_applied"] == "1" and r["config_version"] == "2", r
prev = max(t for t in rows if t < tick)
assert rows[prev]["config_version"] == "1", rows[prev]
def step(t):
    before = max(b for b in rows if b < t)  # periods skipped after an overrun have no row
    return max(abs(float(rows[t][c]) - float(rows[before][c])) for c in ("u1", "u2"))
marked = sorted(t for t, row in rows.items() if row["config_applied"] == "1")
assert len(marked) == 52, len(marked)  # 1 + SIGHUP + 50
assert marked[0] == tick, (marked[0], tick)
# One encoder count moves Kp' xidot = -Kp' A (x + q) by Kp' A delta = 0.8 * 500 * 2pi/2000
# = 1.26 V, so u steps that much between ordinary ticks. The reload must not step more than the
# ordinary ticks of the second before it (the exact bound is in tests/unit/runtime/test_reload.cpp).
# That compares one period's step: if a loaded machine skipped periods right before the reload's
# tick, its step spans several and proves nothing, and the next reload that changes the gains
# is compared instead (SIGHUP's: Ki' and Ko back; then the first of the 50: Ki').
compared = [t for t in marked[:3] if t - 1 in rows]
assert compared, f"periods skipped before each of the reloads at ticks {marked[:3]}"
t = compared[0]
ordinary = max(step(o) for o in range(t - 1000, t) if o in rows and o - 1 in rows)
assert step(t) <= ordinary + 1e-9, f"step {step(t)} V at the reload at tick {t}, ordinary {ordinary} V"
PY
# 6. run.reload_on_change: writing the file (as an editor does: a new file renamed over it)
#    reloads it; a bad write is refused and changes nothing.
overlay "$WORK/original.yaml" "$CFG" run.reload_on_change=true
DAEMON_OUT=$WORK/out2 start_daemon "$CFG"
sleep 0.5
[ "$(field '["config_version"]')" = 1 ] || fail "watch: version is not 1 at start"
overlay "$WORK/original.yaml" "$CFG.new" 'controller.synthetic_velocity.Ki=[9.0, 9.0]' run.reload_on_change=true
mv "$CFG.new" "$CFG"
wait_until 30 status_is 's["config_version"] == 2' || fail "writing the file did not reload it"
[ "$(field '["gains"]["Ki"]')" = "[9.0, 9.0]" ] || fail "watch: gains not in force"
overlay "$CFG" "$CFG" 'controller.synthetic_velocity.Ki=[9.0, -9.0]'
# The daemon reloads after 200 ms of quiet and logs the refusal: wait for that log line (the
# reload has then been tried), then nothing may have changed.
wait_until 30 grep -q "controller.synthetic_velocity.Ki: expected 2 positive numbers" "$WORK/err" ||
  fail "bad write not logged"
[ "$(field '["config_version"]')" = 2 ] || fail "a bad write changed the configuration"
stop_daemon 0 watch
echo "daemon_reload: ok"
