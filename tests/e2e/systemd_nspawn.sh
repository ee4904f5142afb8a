#!/usr/bin/env bash
# The Debian package and armctld.service under a booted systemd (tests/systemd/e2e-nspawn.sh).
#   bash systemd_nspawn.sh BIN_DIR SOURCE_DIR
# ctest-run-serial: the watchdog and restart timings must not share the CPUs with builds
# ctest-labels: no-sanitize
# Exit 77 (a machine that cannot run containers at all) shows as skipped in CTest; everywhere
# else every check must pass.
set -uo pipefail
exec bash "$2/tests/systemd/e2e-nspawn.sh" "$1" "$2"
