#!/usr/bin/env bash
# 100 live reloads in 10 s (valid and invalid alternating) on an AddressSanitizer +
# LeakSanitizer build of the daemon: all answered, no drop, no leak, clean exit.
#   bash reload_asan.sh BIN_DIR SOURCE_DIR
# ctest-timeout: 900
set -euo pipefail
BUILD_DIR=$1 exec "$2/scripts/reload-stress" --asan --reloads 100 --seconds 10
