#!/usr/bin/env bash
# End-to-end: the symlink race against the daemon's reads for a client, a short run of
# scripts/peer-read-race (3 s each for reload and for start --trajectory naming a CSV): an
# unprivileged client swaps a link between its decoy and a root-only file while it asks the
# daemon to read the link; no reply may quote the root-only file. Skipped unless root.
#   bash peer_read_race.sh BIN_DIR SOURCE_DIR
set -euo pipefail
BIN=$1
SRC=$2
[ "$(id -u)" = 0 ] || { echo "SKIP: needs root (the daemon must read as root)"; exit 77; }
out=$("$SRC/scripts/peer-read-race" --bin "$BIN" --seconds 3 2>&1) || {
  echo "FAIL: a client read a file it may not read through a symlink race:" >&2
  echo "$out" >&2
  exit 1
}
echo "$out"
# The race was live: the link pointed at the decoy for some of the reads, at the secret for
# others (refused); a run where it never moved would prove nothing.
grep -Eq "^reload: [0-9]+ requests in 3 s, [1-9][0-9]* replies quoted the decoy, [1-9][0-9]* refused, 0 secret" <<<"$out" ||
  { echo "FAIL: reload race not live: $out" >&2; exit 1; }
grep -Eq "^trajectory: [0-9]+ requests in 3 s, [1-9][0-9]* replies quoted the decoy, [1-9][0-9]* refused, 0 secret" <<<"$out" ||
  { echo "FAIL: trajectory race not live: $out" >&2; exit 1; }
echo "ok: no secret line leaked through the symlink race"
