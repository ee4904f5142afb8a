#!/usr/bin/env bash
# End-to-end: the files armctld (root here) and armctl write, where a hostile user could plant
# links (config/output_file.h): a --summary or telemetry path that is a symlink (to a copy of
# /etc/passwd, dangling, to an empty file) is refused naming the file, and what the link points
# to is untouched; on a full disk (a 64 KiB tmpfs, root only) neither the summary nor the black
# box leaves a partial or 0-byte file behind, and the error names the file.
#   bash output_files.sh BIN_DIR SOURCE_DIR
set -euo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"
MNT=
cleanup_mount() {
  [ -n "$MNT" ] && umount "$MNT" 2>/dev/null || true
  cleanup
}
trap cleanup_mount EXIT
bench_config "$WORK/sim.yaml"

# ---- 1. --summary through a symlink: refused, the target untouched ------------------------------
cp /etc/passwd "$WORK/passwd"
ln -s "$WORK/passwd" "$WORK/summary.json"
start_daemon "$WORK/sim.yaml" --telemetry /dev/null --summary "$WORK/summary.json"
stop_daemon 1
cmp -s /etc/passwd "$WORK/passwd" || fail "--summary wrote through the symlink into the passwd copy"
[ -L "$WORK/summary.json" ] || fail "the symlink at --summary was replaced"
grep -q -- "--summary $WORK/summary.json: cannot write: is a symbolic link; not followed" "$WORK/err" ||
  fail "the refused --summary is not named"
echo "ok: --summary through a symlink refused, its target untouched"

# ---- 2. telemetry at a dangling symlink, at a symlink to an empty file: refused --------------
ln -s "$WORK/created-by-root" "$WORK/dangling.csv"
: >"$WORK/empty"
ln -s "$WORK/empty" "$WORK/to-empty.csv"
for link in "$WORK/dangling.csv" "$WORK/to-empty.csv"; do
  rc=0
  out=$(timeout 60 "$BIN/armctld" --config "$WORK/sim.yaml" --telemetry "$link" 2>&1) || rc=$?
  [ "$rc" = 2 ] || fail "armctld with telemetry at $link: exit $rc"
  grep -q "$link: telemetry path is a symbolic link; not followed" <<<"$out" ||
    fail "telemetry at $link: $out"
  rc=0
  out=$(timeout 60 "$BIN/armctl" simulate --config "$WORK/sim.yaml" --telemetry "$link" 2>&1) || rc=$?
  [ "$rc" != 0 ] || fail "armctl simulate wrote telemetry through $link"
  grep -q "$link: telemetry path is a symbolic link; not followed" <<<"$out" ||
    fail "simulate telemetry at $link: $out"
done
[ ! -e "$WORK/created-by-root" ] || fail "a dangling telemetry symlink had its target created"
[ ! -s "$WORK/empty" ] || fail "a telemetry symlink to an empty file had it filled"
echo "ok: telemetry through a symlink refused (daemon and simulate), the targets untouched"

# ---- 3. a full disk leaves no partial summary or black box ------------------------------------
if [ "$(id -u)" != 0 ]; then
  echo "skipped: the full-disk case needs root (a 64 KiB tmpfs)"
  exit 0
fi
MNT=$WORK/full
mkdir "$MNT"
mount -t tmpfs -o size=64k tmpfs "$MNT" || { MNT=; echo "skipped: cannot mount a tmpfs"; exit 0; }
dd if=/dev/zero of="$MNT/filler" bs=4k 2>/dev/null || true  # until ENOSPC
overlay "$WORK/sim.yaml" "$WORK/fault.yaml" "plant.faults=[{kind: dac_write_fail, at_s: 1.0}]" \
  blackbox.dir="$MNT"
start_daemon "$WORK/fault.yaml" --telemetry /dev/null --summary "$MNT/summary.json"
wait_until 60 status_is 's["state"] == "Fault"' || fail "state $(field '["state"]'), expected Fault"
wait_until 30 grep -q "black box: cannot write" "$WORK/err" || fail "the black box's failure not logged"
stop_daemon 1
left=$(ls -A "$MNT")
[ "$left" = filler ] || fail "a full disk left files behind: $(ls -lA "$MNT" | tr '\n' ' ')"
grep -q "black box: cannot write $MNT/blackbox-[0-9-]*-tick[0-9]*.csv: " "$WORK/err" ||
  fail "the black box's failure does not name the file: $(grep "black box" "$WORK/err" | head -3)"
grep -q -- "--summary $MNT/summary.json: cannot write: No space left on device" "$WORK/err" ||
  fail "the summary's failure does not name the file"
echo "ok: a full disk leaves no partial summary or black box, and each error names its file"
