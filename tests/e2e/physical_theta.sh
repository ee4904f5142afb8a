#!/usr/bin/env bash
# End-to-end: a theta that is no arm, and samples that are no rig's. `armctld --check-config`
# refuses a model.theta or plant.theta whose M-bar (44) is not positive definite at some q2
# (every entry positive) or whose friction is negative, at the key's file:line:col and naming
# the parameter; `armctl identify merge` checks a fragment's theta again rather than trust its
# `consistent: true`; `armctl identify fit` refuses a NaN or a voltage of 1e300 naming the file
# and line (docs/identification.md).
#   bash physical_theta.sh BIN_DIR SOURCE_DIR
set -uo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"

# Table 1 with theta_5 = 0.2: all positive, det M-bar < 0 at q2 = 0.
NO_ARM="[0.048, 0.0037, 0.0033, 0.0161, 0.2, 0.0162, 0.007, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]"
TABLE1="[0.048, 0.0037, 0.0033, 0.0161, 0.022, 0.0162, 0.007, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]"
NEG_FRICTION="[0.048, 0.0037, 0.0033, 0.0161, 0.022, 0.0162, -0.007, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]"

# expect_refused NAME FILE NEEDLE: --check-config exits non-zero naming NEEDLE.
expect_refused() {
  local out rc
  out=$("$BIN/armctld" --check-config "$2" 2>&1)
  rc=$?
  [ "$rc" -ne 0 ] || fail "$1: --check-config accepted it: $out"
  grep -qF -- "$3" <<<"$out" || fail "$1: does not name '$3': $out"
  echo "ok: $1 -> $(grep -F -- "$3" <<<"$out" | head -n 1)"
}

# The bench file with model.theta's list (two lines) replaced by one line.
overlay "$SRC/config/sim.yaml" "$WORK/model.yaml" "model.theta=$NO_ARM"
overlay "$SRC/config/sim.yaml" "$WORK/friction.yaml" "model.theta=$NEG_FRICTION"
line=$(python3 "$E2E_LIB/overlay.py" --line "$SRC/config/sim.yaml" model.theta) || fail "no model.theta in sim.yaml"
expect_refused "model.theta not positive definite" "$WORK/model.yaml" \
  "$WORK/model.yaml:$line:10: model.theta: det M-bar = (theta_1 + 2 theta_2 cos q2) theta_6"
expect_refused "model.theta's q2 named" "$WORK/model.yaml" "is -0.0006152 at q2 = 0.0 deg"
expect_refused "negative friction" "$WORK/friction.yaml" \
  "$WORK/friction.yaml:$line:10: model.theta: theta_7 = -0.007 is not positive (the viscous friction of joint 1)"
printf 'plant:\n  substeps: 4\n  theta: %s\n' "$NO_ARM" >"$WORK/plant.yaml"
expect_refused "plant.theta not positive definite" "$WORK/plant.yaml" \
  "$WORK/plant.yaml:3:10: plant.theta: det M-bar = "
printf 'plant:\n  theta: %s\n' "$TABLE1" >"$WORK/good.yaml"
"$BIN/armctld" --check-config "$WORK/good.yaml" >/dev/null 2>&1 || fail "Table 1 as plant.theta was refused"

# A fragment that says consistent: true of a theta that is no arm: the merge refuses it.
cat >"$WORK/lie.yaml" <<YAML
model:
  theta: $NO_ARM
identification:
  theta_std_error: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
  consistent: true
  warnings: []
YAML
out=$("$BIN/armctl" identify merge "$WORK/lie.yaml" --merge-into "$SRC/config/sim.yaml" \
  --out "$WORK/merged.yaml" 2>&1)
rc=$?
[ "$rc" -ne 0 ] || fail "identify merge took a fragment that is no arm: $out"
[ ! -e "$WORK/merged.yaml" ] || fail "identify merge wrote $WORK/merged.yaml"
grep -qF "$WORK/lie.yaml: model.theta: not a physical arm: det M-bar" <<<"$out" ||
  fail "identify merge does not name the problem: $out"
grep -qF "(identification.consistent: true says otherwise)" <<<"$out" ||
  fail "identify merge does not say the fragment's claim is wrong: $out"
echo "ok: identify merge of a lying fragment -> exit $rc: $out"

# identify fit: a NaN and a voltage of 1e300 in a driven row, named by file and line.
python3 - "$WORK" <<'PY'
import math, sys
work = sys.argv[1]
rows = ["tick,t,state,q1,q2,y1,y2,yd1,yd2,u1,u2,ec"]
for k in range(6000):
    t = k * 1e-3
    q1, q2 = 0.8 + 0.5 * math.sin(2.5 * t), 1.4 + 0.6 * math.sin(3.5 * t)
    y1 = 0.115 * math.cos(q1) + 0.13 * math.cos(q1 + q2)
    y2 = 0.115 * math.sin(q1) + 0.13 * math.sin(q1 + q2)
    rows.append(f"{k},{t:.6f},Running,{q1:.9g},{q2:.9g},{y1:.9g},{y2:.9g},{y1:.9g},{y2:.9g},"
                f"{0.3 * math.cos(2.5 * t):.6g},{0.2 * math.cos(3.5 * t):.6g},0")
for name, cell in (("nan", "nan"), ("huge", "1e300")):
    bad = list(rows)
    cells = bad[3001].split(",")
    cells[9] = cell
    bad[3001] = ",".join(cells)
    open(f"{work}/{name}.csv", "w").write("\n".join(bad) + "\n")
PY
for case in "nan:u1 = nan is not a finite number" "huge:u1 = 1e+300 is beyond +-10 V"; do
  name=${case%%:*}
  needle="$WORK/$name.csv:3002: ${case#*:}"
  out=$("$BIN/armctl" identify fit "$WORK/$name.csv" --out "$WORK/$name-theta.yaml" 2>&1)
  rc=$?
  [ "$rc" -ne 0 ] || fail "identify fit of $name.csv exited 0: $out"
  [ ! -e "$WORK/$name-theta.yaml" ] || fail "identify fit of $name.csv wrote a fragment"
  grep -qF -- "$needle" <<<"$out" || fail "identify fit of $name.csv does not name '$needle': $out"
  echo "ok: identify fit $name.csv -> exit $rc: $out"
done
echo "physical_theta: all checks passed"
