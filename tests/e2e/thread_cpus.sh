#!/usr/bin/env bash
# End-to-end: the loop thread has its CPU to itself. Every other thread of a running armctld
# (supervisor, telemetry writer, logger) is kept off the loop's CPU; `loop.cpu: auto` takes the
# last CPU the process may use, or none when it may use only one (under taskset -c 0); every
# thread is named. Read from /proc/PID/task/*/status, as ps -L and top -H show them.
#   bash thread_cpus.sh BIN_DIR SOURCE_DIR
set -euo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"
bench_config "$WORK/auto.yaml"
grep -q "^  cpu: auto" "$WORK/auto.yaml" || fail "the shipped sim.yaml does not say loop.cpu: auto"

# start CONFIG [launcher...]: runs armctld and waits (up to 60 s: a sanitized build is slow)
# until its loop thread exists and has ticked.
start() {
  local cfg=$1
  shift
  local -a DAEMON_LAUNCHER=("$@")
  launch_daemon "$cfg" --telemetry /dev/null
  wait_until 60 ticking || fail "armctld did not come up within 60 s"
}
ticking() {
  answering && grep -qx armctl-loop /proc/"$DPID"/task/*/comm 2>/dev/null &&
    ctl status --json 2>/dev/null | grep -q '"ticks_run":[1-9]'
}

# check EXPECTED_LOOP_CPU ("none" or N) EXPECTED_OTHERS (a cpu list, e.g. 0 or 0-2)
check() {
  "$BIN/armctl" status --json --socket "$SOCK" >"$WORK/status.json"
  python3 - "$DPID" "$1" "$2" "$WORK/status.json" <<'PY'
import glob, json, sys

pid, want_loop, want_others, status_path = sys.argv[1:5]

def cpus(text):
    out = set()
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.update(range(int(lo), int(hi or lo) + 1))
    return out

threads = []
for path in glob.glob(f"/proc/{pid}/task/*/status"):
    fields = dict(line.split(":\t", 1) for line in open(path).read().splitlines() if ":\t" in line)
    threads.append((fields["Name"].strip(), cpus(fields["Cpus_allowed_list"].strip())))
names = sorted(n for n, _ in threads)
for need in ("armctld", "armctl-loop", "armctl-telem", "armctl-stream", "armctl-log"):
    assert need in names, f"no thread named {need}: {names}"
loop = [c for n, c in threads if n == "armctl-loop"]
assert len(loop) == 1, names
others = [(n, c) for n, c in threads if n != "armctl-loop"]
status = json.load(open(status_path))
if want_loop == "none":
    assert status["loop_cpu"] is None, status["loop_cpu"]
    assert loop[0] == cpus(want_others), f"unpinned loop on {sorted(loop[0])}"
else:
    cpu = int(want_loop)
    assert status["loop_cpu"] == cpu, f"status loop_cpu {status['loop_cpu']}, expected {cpu}"
    assert loop[0] == {cpu}, f"loop thread allowed on {sorted(loop[0])}, expected {{{cpu}}}"
    for name, c in others:
        assert cpu not in c, f"thread {name} may run on the loop's CPU {cpu}: {sorted(c)}"
for name, c in others:
    assert c == cpus(want_others), f"thread {name} on {sorted(c)}, expected {want_others}"
assert status["housekeeping_cpus"] == want_others, status["housekeeping_cpus"]
# The kernel's work still on the loop's CPU: each interrupt named is one /proc says is allowed
# and delivered there (none when the loop is not pinned).
irqs = status["loop_cpu_interrupts"]
assert isinstance(irqs, list) and isinstance(status["loop_cpu_unbound_workqueues"], bool), status
if want_loop == "none":
    assert irqs == [], irqs
for entry in irqs:
    number = entry.split(" ", 1)[0]
    allowed_irq = cpus(open(f"/proc/irq/{number}/smp_affinity_list").read().strip())
    assert int(want_loop) in allowed_irq, f"{entry}: allowed on {sorted(allowed_irq)}"
print(f"ok: loop {want_loop}, others {want_others}: " +
      ", ".join(f"{n}={sorted(c)}" for n, c in sorted(threads)))
PY
}

allowed=$(python3 -c 'import os; print(" ".join(map(str, sorted(os.sched_getaffinity(0)))))')
read -r -a allowed_cpus <<<"$allowed"
n=${#allowed_cpus[@]}
# cpu_list EXCLUDED CPU...: the CPUs but EXCLUDED, in the kernel's cpu-list notation ("0-2,5").
cpu_list() {
  python3 - "$@" <<'PY'
import sys
a = [int(x) for x in sys.argv[2:] if x != sys.argv[1]]
out, i = [], 0
while i < len(a):
    j = i
    while j + 1 < len(a) and a[j + 1] == a[j] + 1:
        j += 1
    out.append(str(a[i]) if i == j else f"{a[i]}-{a[j]}")
    i = j + 1
print(",".join(out))
PY
}
if [ "$n" -ge 2 ]; then
  # auto: the last allowed CPU is the loop's; the rest is everyone else's.
  last=${allowed_cpus[$((n - 1))]}
  others=$(cpu_list "$last" $allowed)
  start "$WORK/auto.yaml"
  check "$last" "$others" || fail "loop.cpu auto on CPUs $allowed"
  logged "real-time: housekeeping affinity: ok (supervisor, telemetry, stream, logger on CPUs $others)" ||
    fail "the housekeeping CPUs are not logged"
  stop_daemon
  # An explicit CPU (the first allowed one) keeps working, and is taken out of housekeeping.
  first=${allowed_cpus[0]}
  overlay "$WORK/auto.yaml" "$WORK/first.yaml" loop.cpu="$first"
  start "$WORK/first.yaml"
  check "$first" "$(cpu_list "$first" $allowed)" || fail "loop.cpu: $first"
  stop_daemon
else
  echo "one CPU allowed: the two-CPU checks are not possible here"
fi

# One CPU allowed (taskset -c CPU): auto pins nothing, and nothing is moved.
one=${allowed_cpus[0]}
start "$WORK/auto.yaml" taskset -c "$one"
check none "$one" || fail "loop.cpu auto under taskset -c $one"
logged "real-time: affinity: ok (not pinned" || fail "an unpinned loop is not logged"
stop_daemon
echo "thread_cpus: ok"
