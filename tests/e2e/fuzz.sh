#!/usr/bin/env bash
# ctest-timeout: 900
# ctest-labels: no-sanitize
# CTest wrapper: libFuzzer on the parsers of outside input (config, request, framer, telemetry),
# ARMCTL_FUZZ_SECONDS each (default 20), after building them into BIN_DIR/fuzz; fails on any
# crash, contract violation, hang, leak or sanitizer report (scripts/fuzz). The four targets
# run side by side (sharing CI's cores, so fewer executions each) so that the test's wall time
# is the compilation plus one run, within CI's budget. The timeout is for a hang: on a fresh
# tree the compilation (clang-14, ASan + UBSan) beside the gates' builds, on a slow or loaded
# machine, takes minutes.
#   bash fuzz.sh BIN_DIR SOURCE_DIR
set -euo pipefail
BUILD_DIR=$1 exec "$2/scripts/fuzz" --target all --seconds "${ARMCTL_FUZZ_SECONDS:-20}" --jobs 4
