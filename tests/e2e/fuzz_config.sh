#!/usr/bin/env bash
# CTest wrapper: 60 s of libFuzzer on the configuration loader (ARMCTL_FUZZ_SECONDS to change).
#   bash fuzz_config.sh BIN_DIR SOURCE_DIR
set -euo pipefail
BUILD_DIR=$1 exec "$2/scripts/fuzz-config" --seconds "${ARMCTL_FUZZ_SECONDS:-60}"
