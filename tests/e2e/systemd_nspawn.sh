#!/usr/bin/env bash
# The Debian package and armctld.service under a booted systemd (tests/systemd/e2e-nspawn.sh).
#   bash systemd_nspawn.sh BIN_DIR SOURCE_DIR
# ctest-run-serial: the watchdog and restart timings must not share the CPUs with builds
# ctest-timeout: 1200
# (cpack, lintian, the first mmdebstrap of the cached root, a boot and several service restarts:
# more than the default 300 s on a slow machine; the timeout is for a hang.)
# ctest-labels: no-sanitize
# Exit 77 (a machine that cannot run containers at all) shows as skipped in CTest; everywhere
# else every check must pass.
set -uo pipefail
exec bash "$2/tests/systemd/e2e-nspawn.sh" "$1" "$2"
