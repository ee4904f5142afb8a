#!/usr/bin/env bash
# The real-time rules, proven on the running daemon: 60 s (ARMCTL_PROOF_SECONDS) of armctld on
# the sim backend with SCHED_FIFO and mlockall. After a 5 s warm-up, the loop thread makes no
# heap allocation (the daemon's malloc hook counts them) and takes no page fault (its counters
# from /proc and getrusage(RUSAGE_THREAD)); every tick reaches the telemetry, none is dropped.
#   bash realtime_proof.sh BIN_DIR SOURCE_DIR
# ctest-timeout: 240
# ctest-labels: no-sanitize
set -euo pipefail
BIN=$1
SRC=$2
SECONDS_TO_RUN=${ARMCTL_PROOF_SECONDS:-60}
WARMUP=5
. "$SRC/tests/e2e/lib/daemon.sh"
[ "$(id -u)" -eq 0 ] || { echo "SKIP: needs root for SCHED_FIFO and mlockall"; exit 77; }

# Shared, noisy machines: overruns are counted, not faulted (timing is measured elsewhere).
bench_config "$WORK/sim.yaml" loop.realtime=enforce

# Until it answers (mlockall and the heap prefault come first; a loaded machine is slow at them).
start_daemon "$WORK/sim.yaml" --duration "$SECONDS_TO_RUN" --telemetry "$WORK/run.csv" \
  --summary "$WORK/summary.json"
sleep "$WARMUP"
ctl status --json >"$WORK/warm.json" || fail "status after warm-up"
reap_daemon 0

python3 - "$WORK/warm.json" "$WORK/summary.json" "$WORK/run.csv" "$SECONDS_TO_RUN" "$WARMUP" <<'PY'
import json, sys
import telemetry
warm, end = (json.load(open(p)) for p in sys.argv[1:3])
duration, warmup = float(sys.argv[4]), float(sys.argv[5])
problems = []
if warm["loop_allocations"] is None:
    print("SKIP: allocations are not counted in this build (sanitizer)")
    sys.exit(77)
allocs = end["loop_allocations"] - warm["loop_allocations"]
minor = end["loop_page_faults"]["minor"] - warm["loop_page_faults"]["minor"]
major = end["loop_page_faults"]["major"] - warm["loop_page_faults"]["major"]
ticks = end["ticks_run"] - warm["ticks_run"]
missed = end["missed_periods"] - warm["missed_periods"]
# The periods the proof covers after warm-up: from the warm-up status's trajectory time to the
# --duration (the run ends when t reaches it).
periods = (duration - warm["t_s"]) * 1000
print(f"after {warmup:.0f} s warm-up, over {ticks} ticks ({ticks / 1000:.1f} s): "
      f"{allocs} allocations, {minor} minor / {major} major page faults in the loop thread")
print(f"from the loop's start: {end['loop_allocations']} allocations, "
      f"{end['loop_page_faults']['minor']} minor / {end['loop_page_faults']['major']} major "
      f"page faults, {end['overruns']} overruns, {end['telemetry_dropped']} telemetry drops")
if allocs != 0: problems.append(f"{allocs} allocations after warm-up")
if minor != 0 or major != 0: problems.append(f"{minor} minor / {major} major page faults after warm-up")
# The proof must cover the run: the loop ticked on to the end. How many periods a loaded machine
# makes it skip is timing (reported, and measured by scripts/latency-vs-cyclictest), not asserted
# here beyond "most of them ran".
print(f"after warm-up: {ticks} ticks run, {missed} periods skipped, of about {periods:.0f}")
if ticks + missed < 0.99 * periods: problems.append(f"the loop stopped: {ticks + missed} periods of {periods:.0f} after warm-up")
if ticks < 0.5 * periods: problems.append(f"only {ticks} ticks after warm-up, {missed} periods skipped")
if end["telemetry_dropped"] != 0: problems.append(f"{end['telemetry_dropped']} telemetry drops")
rows = telemetry.rows(sys.argv[3])
if len(rows) != end["ticks_run"]: problems.append(f"{len(rows)} telemetry rows for {end['ticks_run']} ticks")
faults = [r for r in rows if r["state"] == "Fault"]
if faults: problems.append(f"a fault at tick {faults[0]['tick']}: {faults[0]['fault']}")
if problems:
    print("FAIL: " + "; ".join(problems))
    sys.exit(1)
print("PASS: no allocation and no page fault in the loop thread after warm-up")
PY
