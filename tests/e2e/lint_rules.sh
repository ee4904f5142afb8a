#!/usr/bin/env bash
# scripts/lint's file-length rule (no .h, .cpp, .sh or .py file in src/, hal/, tests/ over 500
# lines): on a copy of the script beside a small tree it passes with files of 500 lines and
# fails with one of 501, naming that file and its count, and only that one.
#   bash lint_rules.sh BIN_DIR SOURCE_DIR
set -uo pipefail
TREE=$(mktemp -d)
trap 'rm -rf "$TREE"' EXIT
die() { echo "FAIL: $*" >&2 && exit 1; }

lines() { # lines N FILE: a file of N comment lines
  mkdir -p "$(dirname "$2")"
  seq "$1" | sed 's|^|// |' >"$2"
}

mkdir -p "$TREE/scripts"
cp "$2/scripts/lint" "$TREE/scripts/lint"
lines 500 "$TREE/src/room/at_limit.h"
lines 500 "$TREE/hal/at_limit.cpp"
lines 500 "$TREE/tests/e2e/at_limit.sh"
lines 900 "$TREE/docs/long.md"       # not in src/, hal/ or tests/: not checked
lines 900 "$TREE/src/room/table.txt" # not a source kind: not checked

out=$("$TREE/scripts/lint" --only length 2>&1) || die "files of 500 lines are refused: $out"
echo "$out"

lines 501 "$TREE/tests/unit/too_long.py"
out=$("$TREE/scripts/lint" --only length 2>&1) && die "a file of 501 lines passes: $out"
echo "$out"
grep -q '^lint: file length: tests/unit/too_long.py: 501 lines' <<<"$out" ||
  die "the refusal does not name the file and its count: $out"
[[ $(grep -c 'lines (at most 500)' <<<"$out") == 1 ]] || die "files within the limit are named: $out"
echo "lint_rules: ok"
