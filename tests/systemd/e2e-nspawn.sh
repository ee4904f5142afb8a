#!/usr/bin/env bash
# End-to-end test of the Debian package and armctld.service under a real systemd (PID 1 of a
# systemd-nspawn container booted from a minimal Debian 12 root):
#
#   bash tests/systemd/e2e-nspawn.sh BIN_DIR SOURCE_DIR
#
# BIN_DIR is a configured and built tree (it has CPackConfig.cmake); the .deb is made from it
# with cpack into a scratch directory. The root file system is built once with mmdebstrap from
# Debian's archive and cached (ARMCTL_ROOTFS_CACHE, default /var/cache/armctl/rootfs); every
# run boots a throw-away overlay of it. Checks, in order:
#   package    lintian: no errors (when lintian is installed)
#   install    apt-get install ./armctl_*.deb in the booted container: user armctl (in iocard),
#              /dev/cpu_dma_latency root:armctl 0660, nothing started
#   unit       systemd-analyze verify; systemd-analyze security <= 4.0
#   start      bench drop-in, systemctl start: active (running) once READY=1 came, state Ready,
#              u = 0 V, real-time set-up reported
#   socket     armctl status as a member of group armctl: answered; as another user: refused
#   reload     controller.synthetic_velocity.Ki edited, systemctl reload: gains and config_hash
#              change in armctl status
#   watchdog   armctl start (Running), SIGSTOP: killed by the watchdog, outputs zeroed
#              (ExecStopPost), restarted, back in Ready at 0 V; the previous run's telemetry kept
#   stop       armctl start, systemctl stop: exit 0, ramp to 0 V, telemetry flushed (rows on
#              disk = rows the daemon counted), ExecStopPost zeroed the outputs
#   cpu        CPU-isolation drop-in + loop.cpu 1: loop thread on CPU 1, the rest on CPU 0
#   upgrade    dpkg -i over a running daemon: not restarted, edited conffile kept
#   purge      apt-get purge while running: safe stop, --zero-outputs, nothing left behind
#
# Exits 0 when every check passed, 1 on a failure. It prints "SKIP: ..." and exits 77 only when
# this machine cannot run it at all (not root, no namespaces, tools neither present nor
# installable); tests/e2e/systemd_nspawn.sh turns that into a pass for CTest.
# Env: ARMCTL_ROOTFS_CACHE, ARMCTL_E2E_KEEP=1 (keep the scratch directory), ARMCTL_DEB (test
# this .deb instead of packaging BIN_DIR).
set -euo pipefail

BIN=${1:?usage: e2e-nspawn.sh BIN_DIR SOURCE_DIR}
SRC=${2:?usage: e2e-nspawn.sh BIN_DIR SOURCE_DIR}
CACHE=${ARMCTL_ROOTFS_CACHE:-/var/cache/armctl/rootfs}
# Bump when the base package list changes: the cache is rebuilt.
ROOTFS_STAMP="bookworm v1: systemd systemd-sysv dbus procps man-db"
BASE_PACKAGES=systemd,systemd-sysv,dbus,procps,man-db
MIRRORS=("deb http://deb.debian.org/debian bookworm main"
  "deb http://deb.debian.org/debian bookworm-updates main"
  "deb http://deb.debian.org/debian-security bookworm-security main")

T0=$(date +%s)
elapsed() { echo $(($(date +%s) - T0)); }
log() { printf '[%3ss] %s\n' "$(elapsed)" "$*"; }
skip() {
  echo "SKIP: $*"
  exit 77
}

WORK=
NSPAWN_PID=
LEADER=
MERGED_MOUNTED=
PASSED=0
cleanup() {
  local rc=$?
  if [ -n "$NSPAWN_PID" ] && kill -0 "$NSPAWN_PID" 2>/dev/null; then
    [ -n "$LEADER" ] && nsenter -t "$LEADER" -a systemctl poweroff >/dev/null 2>&1 || true
    for _ in $(seq 50); do kill -0 "$NSPAWN_PID" 2>/dev/null || break; sleep 0.2; done
    kill -KILL "$NSPAWN_PID" 2>/dev/null || true
    wait "$NSPAWN_PID" 2>/dev/null || true
  fi
  if [ -n "$MERGED_MOUNTED" ]; then umount "$WORK/root" 2>/dev/null || umount -l "$WORK/root" || true; fi
  if [ -n "$WORK" ]; then
    if [ "${ARMCTL_E2E_KEEP:-0}" = 1 ] || [ "$rc" != 0 ]; then
      echo "scratch directory kept: $WORK"
    else
      rm -rf "$WORK"
    fi
  fi
  exit "$rc"
}
trap cleanup EXIT

fail() {
  echo "FAIL: $*" >&2
  if [ -n "$LEADER" ]; then
    echo "--- journal of armctld.service (last 60 lines)" >&2
    ct journalctl -u armctld.service --no-pager -n 60 -o short-monotonic >&2 || true
    ct systemctl status armctld.service --no-pager >&2 || true
  fi
  echo "$PASSED passed, 1 failed"
  exit 1
}
ok() {
  PASSED=$((PASSED + 1))
  log "ok - $*"
}

# --- can this machine do it? ------------------------------------------------------------------
[ "$(uname -s)" = Linux ] || skip "needs Linux"
[ "$(id -u)" = 0 ] || skip "needs root (systemd-nspawn boots a container)"
[ -r /proc/self/ns/pid ] && [ -r /proc/self/ns/mnt ] || skip "no PID/mount namespaces"

need=()
command -v systemd-nspawn >/dev/null || need+=(systemd-container)
if [ ! -f "$CACHE/.armctl-rootfs" ] || [ "$(cat "$CACHE/.armctl-rootfs")" != "$ROOTFS_STAMP" ]; then
  command -v mmdebstrap >/dev/null || need+=(mmdebstrap)
fi
command -v lintian >/dev/null || need+=(lintian)
if ((${#need[@]})); then
  log "installing ${need[*]}"
  if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}"; } \
    >/tmp/armctl-e2e-apt.log 2>&1; then
    # lintian is a bonus; the container tools are not.
    command -v systemd-nspawn >/dev/null || skip "systemd-container cannot be installed (see /tmp/armctl-e2e-apt.log)"
    if [ ! -f "$CACHE/.armctl-rootfs" ] && ! command -v mmdebstrap >/dev/null; then
      skip "mmdebstrap cannot be installed and no cached root at $CACHE"
    fi
  fi
fi

WORK=$(mktemp -d /var/tmp/armctl-e2e.XXXXXX)
ct() { nsenter -t "$LEADER" -a env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8 "$@"; }
. "$SRC/tests/e2e/lib/wait.sh"
# bench_set KEY=VALUE...: the container's /etc/armctl/bench.yaml with the keys (dotted paths) set
# in place, through the container's root from here (tests/e2e/lib/overlay.py: a key the file
# does not have is a failure naming it).
bench_set() {
  local file=$WORK/root/etc/armctl/bench.yaml
  python3 "$SRC/tests/e2e/lib/overlay.py" "$file" "$file" "$@" || fail "could not set $* in /etc/armctl/bench.yaml"
}
# journal_to FILE CURSOR PATTERN...: armctld.service's journal (after CURSOR, if not empty) into
# FILE, once every PATTERN is in it (up to 30 s; the checks that follow say what is missing).
# The daemon logs through an asynchronous logger and journald reads the service's streams in its
# own time, so a line can land a moment after the event the test waited for.
journal_to() {
  local file=$1 cursor=$2 p all
  shift 2
  for _ in $(seq 300); do
    ct journalctl -u armctld.service ${cursor:+"--after-cursor=$cursor"} --no-pager -o cat >"$file"
    all=1
    for p in "$@"; do grep -q -- "$p" "$file" || all=; done
    [ -n "$all" ] && return 0
    sleep 0.1
  done
}

# --- the package ------------------------------------------------------------------------------
if [ -n "${ARMCTL_DEB:-}" ]; then
  DEB=$ARMCTL_DEB
else
  [ -f "$BIN/CPackConfig.cmake" ] || fail "$BIN/CPackConfig.cmake missing: is $BIN a configured build tree?"
  (cd "$BIN" && cpack -G DEB -B "$WORK/pkg" --config "$BIN/CPackConfig.cmake") >"$WORK/cpack.log" 2>&1 ||
    { tail -20 "$WORK/cpack.log" >&2; fail "cpack -G DEB failed"; }
  DEB=$(ls "$WORK"/pkg/armctl_*_amd64.deb 2>/dev/null | head -1)
fi
[ -f "$DEB" ] || fail "no .deb (looked for $WORK/pkg/armctl_*_amd64.deb)"
log "package $(basename "$DEB") ($(stat -c %s "$DEB") bytes)"
if dpkg-deb -c "$DEB" | grep -q '\./usr/local/'; then fail "the package installs under /usr/local"; fi
if command -v lintian >/dev/null; then
  lintian --no-tag-display-limit "$DEB" >"$WORK/lintian.txt" 2>&1 || true
  if grep -q '^E:' "$WORK/lintian.txt"; then
    cat "$WORK/lintian.txt" >&2
    fail "lintian reports errors"
  fi
  ok "lintian: 0 errors, $(grep -c '^W:' "$WORK/lintian.txt" || true) warnings"
else
  log "lintian not installed: package check skipped"
fi

# --- the root file system, cached -------------------------------------------------------------
if [ ! -f "$CACHE/.armctl-rootfs" ] || [ "$(cat "$CACHE/.armctl-rootfs")" != "$ROOTFS_STAMP" ]; then
  mkdir -p "$(dirname "$CACHE")"
  exec 9>"$CACHE.lock"
  flock 9
  if [ ! -f "$CACHE/.armctl-rootfs" ] || [ "$(cat "$CACHE/.armctl-rootfs")" != "$ROOTFS_STAMP" ]; then
    # The package's own dependencies go in too, so that installing it needs no download.
    deps=$(dpkg-deb -f "$DEB" Depends | tr ',' '\n' | sed -e 's/^ *//' -e 's/[ (].*//' |
      grep -v '^$' | paste -sd, -)
    log "building the Debian 12 root in $CACHE (once; $BASE_PACKAGES,$deps)"
    rm -rf "$CACHE.new"
    # force-unsafe-io: no fsync per file (a cache, rebuilt when in doubt): twice as fast.
    mmdebstrap --variant=apt --dpkgopt=force-unsafe-io --include="$BASE_PACKAGES,$deps" \
      bookworm "$CACHE.new" \
      "${MIRRORS[@]}" >"$WORK/mmdebstrap.log" 2>&1 ||
      { tail -20 "$WORK/mmdebstrap.log" >&2; fail "mmdebstrap failed"; }
    echo "$ROOTFS_STAMP" >"$CACHE.new/.armctl-rootfs"
    rm -rf "$CACHE"
    mv "$CACHE.new" "$CACHE"
  fi
  flock -u 9
  exec 9>&-
fi
log "root file system: $CACHE"

# A throw-away overlay of the cached root (a copy where overlayfs is not available).
mkdir -p "$WORK/upper" "$WORK/ovl" "$WORK/root"
if mount -t overlay overlay -o "lowerdir=$CACHE,upperdir=$WORK/upper,workdir=$WORK/ovl" \
  "$WORK/root" 2>/dev/null; then
  MERGED_MOUNTED=1
else
  log "overlayfs unavailable: copying the root"
  cp -a "$CACHE/." "$WORK/root/"
fi
cp "$DEB" "$WORK/root/root/armctl.deb"
: >"$WORK/root/etc/machine-id"
echo armctl-e2e >"$WORK/root/etc/hostname"

# --- boot ------------------------------------------------------------------------------------
# --register=no --keep-unit: no machined or D-Bus needed on the host. CAP_IPC_LOCK is not in
# nspawn's default capability set (mlockall); CAP_SYS_NICE is.
systemd-nspawn --quiet --register=no --keep-unit --machine=armctl-e2e -D "$WORK/root" \
  --capability=CAP_IPC_LOCK --console=passive -b >"$WORK/console.log" 2>&1 &
NSPAWN_PID=$!
for _ in $(seq 600); do
  LEADER=$(pgrep -P "$NSPAWN_PID" | head -1 || true)
  [ -n "$LEADER" ] && [ "$(cat "/proc/$LEADER/comm" 2>/dev/null)" = systemd ] && break
  LEADER=
  kill -0 "$NSPAWN_PID" 2>/dev/null || { cat "$WORK/console.log" >&2; fail "systemd-nspawn exited"; }
  sleep 0.1
done
[ -n "$LEADER" ] || fail "no systemd inside the container"
# is-system-running fails until PID 1 listens on its private socket; then it says starting.
state=
for _ in $(seq 1800); do
  state=$(ct systemctl is-system-running 2>/dev/null || true)
  case "$state" in running | degraded | maintenance | stopping | offline) break ;; esac
  kill -0 "$NSPAWN_PID" 2>/dev/null || { cat "$WORK/console.log" >&2; fail "systemd-nspawn exited"; }
  sleep 0.1
done
case "$state" in
  running | degraded) ;;
  *) fail "container did not boot (is-system-running: '$state')" ;;
esac
[ "$state" = running ] || log "container is $state: $(ct systemctl --failed --plain --no-legend | tr '\n' ' ')"
ok "booted Debian $(ct cat /etc/debian_version) with $(ct systemctl --version | head -1) as PID 1 ($state)"

# /dev of an nspawn container is its own tmpfs; the node the daemon opens is made here as
# devtmpfs would (the host's stays untouched), before the package sets its group.
dma=$(cat /sys/class/misc/cpu_dma_latency/dev 2>/dev/null || echo 10:259)
ct mknod -m 0600 /dev/cpu_dma_latency c "${dma%%:*}" "${dma##*:}"

# --- install -----------------------------------------------------------------------------------
ct apt-get install -y --no-install-recommends /root/armctl.deb >"$WORK/apt.log" 2>&1 ||
  ct sh -c 'apt-get update && apt-get install -y --no-install-recommends /root/armctl.deb' \
    >>"$WORK/apt.log" 2>&1 || { tail -30 "$WORK/apt.log" >&2; fail "apt-get install ./armctl.deb failed"; }
ct getent passwd armctl >/dev/null || fail "no user armctl after install"
ct id -nG armctl | grep -qw iocard || fail "armctl is not in group iocard: $(ct id -nG armctl)"
[ "$(ct stat -c '%U:%G %a' /dev/cpu_dma_latency)" = "root:armctl 660" ] ||
  fail "/dev/cpu_dma_latency is $(ct stat -c '%U:%G %a' /dev/cpu_dma_latency), expected root:armctl 660"
[ "$(ct systemctl is-active armctld.service || true)" = inactive ] || fail "the install started armctld"
[ "$(ct systemctl is-enabled armctld.service || true)" = disabled ] || fail "the install enabled armctld"
ok "installed with apt (user armctl in iocard, cpu_dma_latency for group armctl, not started)"

# --- the unit ----------------------------------------------------------------------------------
ct systemd-analyze verify armctld.service >"$WORK/verify.txt" 2>&1 || { cat "$WORK/verify.txt" >&2; fail "systemd-analyze verify"; }
[ ! -s "$WORK/verify.txt" ] || { cat "$WORK/verify.txt" >&2; fail "systemd-analyze verify printed warnings"; }
ok "systemd-analyze verify armctld.service: clean"
ct systemd-analyze security --no-pager armctld.service >"$WORK/security.txt" 2>&1 || true
score=$(sed -n 's/.*Overall exposure level for armctld.service: \([0-9.]*\).*/\1/p' "$WORK/security.txt")
[ -n "$score" ] || { cat "$WORK/security.txt" >&2; fail "no exposure level from systemd-analyze security"; }
awk -v s="$score" 'BEGIN { exit !(s <= 4.0) }' || { cat "$WORK/security.txt" >&2; fail "exposure $score > 4.0"; }
ok "systemd-analyze security armctld.service: exposure $(grep -o 'Overall exposure level.*' "$WORK/security.txt" | sed 's/.*: //')"

# --- start on the bench -------------------------------------------------------------------------
ct mkdir -p /etc/systemd/system/armctld.service.d
ct ln -s /usr/share/armctl/systemd/armctld.service.d/bench.conf /etc/systemd/system/armctld.service.d/bench.conf
# The machines that run the tests are shared and noisy: a burst of overruns must not fault the
# bench daemon here (timing is measured by scripts/latency-vs-cyclictest, not asserted by tests).
bench_set loop.overrun_limit=1000 loop.stall_limit_ms=1000
ct useradd --no-create-home --gid users --groups armctl operator
ct useradd --no-create-home --gid users visitor
ct systemctl daemon-reload
t_start=$(date +%s.%N)
ct timeout 40 systemctl start armctld.service || fail "systemctl start armctld"
t_ready=$(date +%s.%N)
show() { ct systemctl show -p "$1" --value armctld.service; }
[ "$(show ActiveState)/$(show SubState)" = active/running ] || fail "after start: $(show ActiveState)/$(show SubState)"
[ "$(show StatusText)" = Ready ] || fail "STATUS= is '$(show StatusText)', expected Ready"
[ "$(show Environment)" = ARMCTL_CONFIG=/etc/armctl/bench.yaml ] || fail "bench drop-in not in force: $(show Environment)"
ok "systemctl start: active (running) after READY=1 in $(awk -v a="$t_start" -v b="$t_ready" 'BEGIN{printf "%.2f", b-a}') s, STATUS=Ready"
journal_to "$WORK/journal.txt" "" 'real-time: SCHED_FIFO' 'real-time: mlockall' 'real-time: cpu_dma_latency'
rt=$(grep -E 'real-time: (mlockall|cpu_dma_latency|SCHED_FIFO)' "$WORK/journal.txt" | sed 's/^<[a-z]*> //' | paste -sd';' -)
log "real-time set-up as logged: $rt"
echo "$rt" | grep -q 'SCHED_FIFO: ok' || fail "SCHED_FIFO failed under the service (CAP_SYS_NICE): $rt"
echo "$rt" | grep -q 'mlockall: ok' || fail "mlockall failed under the service (CAP_IPC_LOCK): $rt"
echo "$rt" | grep -q 'cpu_dma_latency: ok' || fail "/dev/cpu_dma_latency failed under the service: $rt"
ok "real-time set-up under the service: SCHED_FIFO, mlockall, cpu_dma_latency all ok"

# --- the socket: group armctl yes, others no --------------------------------------------------------
as_op() { ct runuser -u operator -- "$@"; }
jget() { python3 -c "import json,sys; d=json.load(sys.stdin); print(json.dumps(d$1) if not isinstance(d$1, str) else d$1)"; }
status() { as_op armctl status --json --config /etc/armctl/bench.yaml; }
st=$(status) || fail "armctl status as operator (group armctl) failed"
[ "$(jget '["state"]' <<<"$st")" = Ready ] || fail "state $(jget '["state"]' <<<"$st"), expected Ready (autostart false)"
[ "$(jget '["u"]' <<<"$st")" = "[0.0, 0.0]" ] || fail "Ready but u = $(jget '["u"]' <<<"$st")"
[ "$(jget '["hal"]' <<<"$st")" = sim ] || fail "hal is $(jget '["hal"]' <<<"$st")"
[ "$(ct stat -c '%U:%G %a' /run/armctl/armctl.sock)" = "armctl:armctl 660" ] ||
  fail "socket is $(ct stat -c '%U:%G %a' /run/armctl/armctl.sock)"
ok "armctl status as a member of armctl: Ready, u = [0, 0] V, socket armctl:armctl 0660"
if out=$(ct runuser -u visitor -- armctl status --socket /run/armctl/armctl.sock 2>&1); then
  fail "armctl status as visitor (not in armctl) was answered: $out"
fi
grep -q 'Permission denied' <<<"$out" || fail "visitor refused, but not by permission: $out"
ok "armctl status as another user: refused ($out)"

# --- reload --------------------------------------------------------------------------------------------
hash0=$(jget '["config_hash"]' <<<"$st")
ki0=$(jget '["gains"]["Ki"]' <<<"$st")
bench_set 'controller.synthetic_velocity.Ki=[9.5, 9.5]'
ct systemctl reload armctld.service || fail "systemctl reload"
# ExecReload sends SIGHUP and returns: the reload follows.
hash_changed() { st=$(status) && [ "$(jget '["config_hash"]' <<<"$st")" != "$hash0" ]; }
wait_until 30 hash_changed || true
hash1=$(jget '["config_hash"]' <<<"$st")
ki1=$(jget '["gains"]["Ki"]' <<<"$st")
[ "$hash1" != "$hash0" ] || fail "config_hash unchanged after reload ($hash0)"
[ "$ki1" = "[9.5, 9.5]" ] || fail "Ki after reload is $ki1"
[ "$(show MainPID)" != 0 ] && [ "$(show NRestarts)" = 0 ] || fail "reload restarted the daemon"
ok "systemctl reload: Ki $ki0 -> $ki1, config_hash $hash0 -> $hash1, same process"

# --- watchdog -------------------------------------------------------------------------------------------
as_op armctl start --config /etc/armctl/bench.yaml >/dev/null || fail "armctl start"
sleep 1  # tracking for a while: the watchdog kill must interrupt a run
# The loop takes the start at its next tick, and publishes that tick's u just after its state.
state_is_not() { st=$(status) && [ "$(jget '["state"]' <<<"$st")" != "$1" ]; }
moving() { st=$(status) && [ "$(jget '["state"]' <<<"$st")" = Running ] && [ "$(jget '["u"]' <<<"$st")" != "[0.0, 0.0]" ]; }
wait_until 30 state_is_not Ready || true
[ "$(jget '["state"]' <<<"$st")" = Running ] || fail "after armctl start: $(jget '["state"]' <<<"$st")"
wait_until 10 moving || fail "Running with u = $(jget '["u"]' <<<"$st")"
pid0=$(show MainPID)
restarts0=$(show NRestarts)
cursor=$(ct journalctl -u armctld.service -n 0 --show-cursor --no-pager | sed -n 's/^-- cursor: //p')
t_stop=$(date +%s.%N)
ct kill -STOP "$pid0"
# WatchdogSec 2 s, TimeoutAbortSec 1 s, ExecStopPost, RestartSec 1 s, then a start to READY=1.
restarted() {
  [ "$(show NRestarts)" != "$restarts0" ] && [ "$(show ActiveState)" = active ] &&
    [ "$(show SubState)" = running ]
}
wait_until 60 restarted || true
t_back=$(date +%s.%N)
[ "$(show NRestarts)" -gt "$restarts0" ] || fail "no restart within 60 s of SIGSTOP"
[ "$(show MainPID)" != "$pid0" ] || fail "same MainPID after the watchdog"
journal_to "$WORK/journal-wd.txt" "$cursor" 'Watchdog timeout' 'armctld --zero-outputs: sim backend: outputs at 0 V'
grep -q 'Watchdog timeout' "$WORK/journal-wd.txt" || fail "no watchdog timeout in the journal"
grep -q 'armctld --zero-outputs: sim backend: outputs at 0 V' "$WORK/journal-wd.txt" ||
  fail "ExecStopPost --zero-outputs did not run after the watchdog kill"
st=$(status)
[ "$(jget '["state"]' <<<"$st")" = Ready ] || fail "after the watchdog restart: $(jget '["state"]' <<<"$st"), expected Ready"
[ "$(jget '["u"]' <<<"$st")" = "[0.0, 0.0]" ] || fail "after the watchdog restart u = $(jget '["u"]' <<<"$st")"
[ "$(jget '["gains"]["Ki"]' <<<"$st")" = "[9.5, 9.5]" ] || fail "restart did not read the edited file"
ct test -s /var/lib/armctl/telemetry.csv.1 || fail "the killed run's telemetry was not kept as telemetry.csv.1"
ct grep -q ',Running,' /var/lib/armctl/telemetry.csv.1 || fail "telemetry.csv.1 has no Running rows"
ok "SIGSTOP: watchdog kill, --zero-outputs, restart to Ready at 0 V in $(awk -v a="$t_stop" -v b="$t_back" 'BEGIN{printf "%.1f", b-a}') s; previous telemetry kept"

# --- stop --------------------------------------------------------------------------------------------------
as_op armctl start --config /etc/armctl/bench.yaml >/dev/null || fail "armctl start (2)"
sleep 1  # tracking for a while: the stop must ramp down a run
wait_until 30 state_is_not Ready || true
[ "$(jget '["state"]' <<<"$st")" = Running ] || fail "not Running before systemctl stop"
cursor=$(ct journalctl -u armctld.service -n 0 --show-cursor --no-pager | sed -n 's/^-- cursor: //p')
ct timeout 20 systemctl stop armctld.service || fail "systemctl stop"
[ "$(show ActiveState)" = inactive ] || fail "after stop: $(show ActiveState)"
[ "$(show Result)" = success ] || fail "stop result: $(show Result)"
[ "$(show ExecMainStatus)" = 0 ] || fail "armctld exited $(show ExecMainStatus) on SIGTERM"
journal_to "$WORK/journal-stop.txt" "$cursor" 'stopping safely' 'armctld: stopped at 0 V' 'rows written' \
  'armctld --zero-outputs: sim backend: outputs at 0 V'
grep -q 'stopping safely' "$WORK/journal-stop.txt" || fail "no safe stop in the journal"
grep -q 'armctld: stopped at 0 V' "$WORK/journal-stop.txt" || fail "no stop summary in the journal"
grep -q 'armctld --zero-outputs: sim backend: outputs at 0 V' "$WORK/journal-stop.txt" ||
  fail "ExecStopPost --zero-outputs did not run after systemctl stop"
rows=$(sed -n 's/.*rows written \([0-9]*\).*/\1/p' "$WORK/journal-stop.txt" | tail -1)
ct cat /var/lib/armctl/telemetry.csv >"$WORK/telemetry.csv"
python3 - "$WORK/telemetry.csv" "$rows" <<'PY' || fail "telemetry after stop is wrong"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == int(sys.argv[2]), (len(rows), sys.argv[2])   # everything counted is on disk
states = [r["state"] for r in rows]
assert "Running" in states and "Stopping" in states, set(states)
last = rows[-1]
assert last["state"] == "Ready" and float(last["u1"]) == 0 and float(last["u2"]) == 0, last
PY
ok "systemctl stop: exit 0, ramp to 0 V, $rows telemetry rows flushed, --zero-outputs ran"

# --- CPU isolation drop-in -------------------------------------------------------------------------------
if [ "$(nproc)" -ge 2 ]; then
  ct ln -s /usr/share/armctl/systemd/armctld.service.d/cpu-isolation.conf \
    /etc/systemd/system/armctld.service.d/cpu-isolation.conf
  bench_set loop.cpu=1
  ct systemctl daemon-reload
  ct timeout 40 systemctl start armctld.service || fail "start with the CPU-isolation drop-in"
  pid=$(show MainPID)
  aff=$(ct sh -c "for t in /proc/$pid/task/*; do printf '%s=%s ' \"\$(cat \$t/comm)\" \"\$(sed -n 's/^Cpus_allowed_list:\t//p' \$t/status)\"; done")
  grep -q 'armctl-loop=1 ' <<<"$aff" || fail "loop thread not on CPU 1: $aff"
  main=$(ct sed -n 's/^Cpus_allowed_list:\t//p' "/proc/$pid/status")
  [ "$main" = 0 ] ||
    fail "main thread not on CPU 0: $aff"
  ct timeout 20 systemctl stop armctld.service || fail "stop (CPU isolation)"
  ok "CPU-isolation drop-in: threads $aff"
else
  log "one CPU only: CPU-isolation check skipped"
fi

# --- upgrade and purge ---------------------------------------------------------------------------------------
ct timeout 40 systemctl start armctld.service || fail "start before the upgrade"
pid=$(show MainPID)
ct dpkg -i /root/armctl.deb >"$WORK/upgrade.log" 2>&1 || { cat "$WORK/upgrade.log" >&2; fail "dpkg -i over the installed package"; }
[ "$(show MainPID)" = "$pid" ] || fail "the upgrade restarted armctld"
grep -q 'still runs version' "$WORK/upgrade.log" || fail "the upgrade did not say that the old daemon still runs"
ct grep -q '^    Ki: \[9.5, 9.5\]' /etc/armctl/bench.yaml || fail "the upgrade replaced the edited conffile"
ok "upgrade over a running daemon: not restarted (told so), edited conffile kept"
cursor=$(ct journalctl -u armctld.service -n 0 --show-cursor --no-pager | sed -n 's/^-- cursor: //p')
ct apt-get purge -y armctl >"$WORK/purge.log" 2>&1 || { cat "$WORK/purge.log" >&2; fail "apt-get purge armctl"; }
journal_to "$WORK/journal-purge.txt" "$cursor" 'armctld: stopped at 0 V' 'armctld --zero-outputs'
grep -q 'armctld: stopped at 0 V' "$WORK/journal-purge.txt" || fail "purge did not stop the daemon safely"
grep -q 'armctld --zero-outputs' "$WORK/journal-purge.txt" || fail "no --zero-outputs when the package was removed"
for f in /lib/systemd/system/armctld.service /var/lib/armctl /etc/armctl \
  /etc/systemd/system/armctld.service.d/bench.conf /usr/sbin/armctld; do
  if ct test -e "$f" || ct test -L "$f"; then fail "$f still there after purge"; fi
done
[ "$(ct systemctl show -p LoadState --value armctld.service)" = not-found ] || fail "unit still loaded after purge"
ok "purge of a running service: safe stop, --zero-outputs, files, state and drop-in links gone"

ct journalctl -u armctld.service --no-pager -o short-monotonic >"$WORK/journal-armctld.txt" || true
ct journalctl -b -p warning --no-pager -o short-monotonic >"$WORK/journal-warnings.txt" || true
ct systemctl poweroff >/dev/null 2>&1 || true
for _ in $(seq 100); do kill -0 "$NSPAWN_PID" 2>/dev/null || break; sleep 0.1; done
wait "$NSPAWN_PID" 2>/dev/null || true
NSPAWN_PID=
LEADER=
log "container powered off"
echo "systemd e2e: $PASSED passed, 0 failed in $(elapsed) s (exposure $score)"
