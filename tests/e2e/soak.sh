#!/usr/bin/env bash
# Soak under load (scripts/soak): the sim daemon for ARMCTL_SOAK_SECONDS (default 120) under
# stress-ng on the other CPU(s) with a client hammering the control socket; fails on any drop,
# fault, loop allocation or page fault, RSS growth, wrong answer or a daemon that stops
# answering. Skipped (77) without SCHED_FIFO permission or a second CPU.
#   bash soak.sh BIN_DIR SOURCE_DIR
# ctest-timeout: 420
# ctest-run-serial
# ctest-labels: no-sanitize
set -euo pipefail
BIN=$1
SRC=$2
seconds=${ARMCTL_SOAK_SECONDS:-120}
if ! chrt -f 80 true 2>/dev/null; then
  echo "skip: no SCHED_FIFO permission (needs root or CAP_SYS_NICE)"
  exit 77
fi
if (($(nproc) < 2)); then
  echo "skip: needs 2 CPUs (the loop CPU and one for the load)"
  exit 77
fi
if ! dpkg-query -W -f='${Status}' stress-ng 2>/dev/null | grep -q "install ok installed" \
  && [ "$(id -u)" -ne 0 ] && ! command -v sudo >/dev/null; then
  echo "skip: stress-ng is not installed and cannot be (no root, no sudo)"
  exit 77
fi
# scripts/soak builds through scripts/setup into BUILD_DIR: the tree these binaries are in.
BUILD_DIR=$(cd "$BIN" && pwd) exec "$SRC/scripts/soak" --duration "$seconds"
