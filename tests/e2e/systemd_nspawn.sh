#!/usr/bin/env bash
# The Debian package and armctld.service under a booted systemd (tests/systemd/e2e-nspawn.sh).
#   bash systemd_nspawn.sh BIN_DIR SOURCE_DIR
# A machine that cannot run containers at all is reported as SKIP and passes (CTest has no skip
# code for the tests/e2e/*.sh glob); everywhere else every check must pass.
set -uo pipefail
bash "$2/tests/systemd/e2e-nspawn.sh" "$1" "$2"
rc=$?
[ "$rc" = 77 ] && exit 0
exit "$rc"
