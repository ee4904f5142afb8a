#!/usr/bin/env bash
# The rooms' layering (docs/architecture.md): scripts/check-layering passes on the tree and fails
# on a copy with one deliberately wrong include, naming the file, the line and the rule; and the
# build itself refuses the same include: the control room's own compile flags (its include
# roots, from the build's flags.make) cannot find a runtime header.
#   bash layering.sh BIN_DIR SOURCE_DIR
set -uo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"

out=$("$SRC/scripts/check-layering" --build "$BIN" "$SRC" 2>&1) ||
  fail "the tree or the build breaks the layering: $out"
echo "$out"

# docs/architecture.md's room table is the script's list, printed.
"$SRC/scripts/check-layering" --table >"$WORK/table"
python3 - "$SRC/docs/architecture.md" "$WORK/table" <<'EOF' ||
import sys
doc, table = open(sys.argv[1]).read(), open(sys.argv[2]).read()
sys.exit(0 if "```\n" + table + "```" in doc else 1)
EOF
  fail "docs/architecture.md's room table is not scripts/check-layering --table"

# A build that does not link what the list allows (scope without tuning), or links past it
# (control seeing runtime), is named with its target.
mkdir -p "$WORK/build/rooms"
sed -e 's/^armctl_scope|armctl_client;armctl_protocol;armctl_tuning;/armctl_scope|armctl_client;armctl_protocol;/' \
  -e 's/^armctl_control|armctl_model|/armctl_control|armctl_model;armctl_runtime|/' \
  "$BIN/rooms/links.txt" >"$WORK/build/rooms/links.txt"
"$SRC/scripts/check-layering" --build "$WORK/build" "$SRC" >/dev/null 2>"$WORK/err"
rc=$?
[ "$rc" -eq 1 ] || fail "check-layering --build exited $rc on a build against the list (expected 1)"
grep -q '^room scope may include tuning, but the build lets none of its targets see tuning' "$WORK/err" ||
  fail "the missing arrow was not named: $(cat "$WORK/err")"
grep -q '^armctl_control: the build lets room control see runtime' "$WORK/err" ||
  fail "the extra link was not named: $(cat "$WORK/err")"

# A copy of the sources with control including runtime (the controllers must never see it).
cp -r "$SRC/src" "$SRC/hal" "$WORK/"
mkdir -p "$WORK/scripts" && cp "$SRC/scripts/check-layering" "$WORK/scripts/"
sed -i '0,/^#include "control\/controller.h"/s//#include "control\/controller.h"\n#include "runtime\/control_core.h"/' \
  "$WORK/src/control/controller.cpp"
grep -q '#include "runtime/control_core.h"' "$WORK/src/control/controller.cpp" ||
  fail "could not plant the wrong include"
"$WORK/scripts/check-layering" "$WORK" >"$WORK/out" 2>"$WORK/err"
rc=$?
[ "$rc" -eq 1 ] || fail "check-layering exited $rc on a wrong include (expected 1)"
grep -q '^src/control/controller.cpp:[0-9]*: room control includes "runtime/control_core.h" of room runtime; control may see only base, model$' "$WORK/err" ||
  fail "check-layering's message: $(cat "$WORK/err")"
cat "$WORK/err"

# A file in no room is refused too (a new folder must be placed in the graph).
mkdir -p "$WORK/src/newroom" && echo '#pragma once' >"$WORK/src/newroom/x.h"
sed -i 's|#include "runtime/control_core.h"||' "$WORK/src/control/controller.cpp"
"$WORK/scripts/check-layering" "$WORK" >/dev/null 2>"$WORK/err"
rc=$?
[ "$rc" -eq 2 ] && grep -q 'src/newroom/x.h: in no room' "$WORK/err" ||
  fail "a file in no room: exit $rc, $(cat "$WORK/err")"

# The compiler, with the control target's own include flags.
flags=$BIN/CMakeFiles/armctl_control.dir/flags.make
if [ -f "$flags" ]; then
  includes=$(sed -n 's/^CXX_INCLUDES = //p' "$flags")
  printf '#include "control/controller.h"\n#include "runtime/control_core.h"\n' >"$WORK/wrong.cpp"
  # shellcheck disable=SC2086  # the include flags are words
  if g++ -std=c++20 -fsyntax-only $includes "$WORK/wrong.cpp" 2>"$WORK/cc"; then
    fail "the control room compiled an include of runtime"
  fi
  grep -q 'runtime/control_core.h: No such file or directory' "$WORK/cc" ||
    fail "the compiler's refusal: $(head -3 "$WORK/cc")"
  printf '#include "control/controller.h"\n#include "model/kinematics.h"\n' >"$WORK/right.cpp"
  # shellcheck disable=SC2086
  g++ -std=c++20 -fsyntax-only $includes "$WORK/right.cpp" 2>"$WORK/cc" ||
    fail "the control room cannot include its own and model's headers: $(head -3 "$WORK/cc")"
  echo "build: the control target's include roots refuse runtime/control_core.h and allow model"
else
  fail "$flags is missing (not a CMake build directory?)"
fi
echo "layering: ok"
