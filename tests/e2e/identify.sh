#!/usr/bin/env bash
# End-to-end identification as docs/identification.md has a lab do it on the rig, with the sim
# daemon standing in for the arm: design an excitation, run it with `armctl start --trajectory`
# while armctld records telemetry, fit theta from that telemetry, merge it into the
# configuration, check and reload the merged file live, and validate the identified model on a
# circle it was not fitted on. Data that cannot identify the model is refused with the reason,
# and a bad fragment or file is a usage error.
#   bash identify.sh BIN_DIR SOURCE_DIR
# ctest-timeout: 600
# ctest-labels: no-sanitize
# (A sanitizer build's daemon misses periods by the hundred; the sim moves the arm through each
# gap under the held output, as the rig's held D/A would, and a fit over rows filled across
# those gaps is farther off the plant's theta than this test allows. The fit's code still runs
# under AddressSanitizer in unit_identification.)
set -euo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"
bench_config "$WORK/sim.yaml"
A="$BIN/armctl"
json() { python3 -c "import json,sys; d=json.load(sys.stdin); print($1)"; }

# Design: a 30 s excitation within the configuration's limits, better conditioned than a plain
# sinusoid (which cannot identify the model at all).
out=$("$A" identify design --config "$WORK/sim.yaml" --duration 30 --out "$WORK/excite.yaml" --json) ||
  fail "identify design: $out"
cond=$(json 'd["condition_number"]' <<<"$out")
python3 -c "import sys; sys.exit(0 if $cond < 10 else 1)" || fail "design condition number $cond"
[ "$(json 'd["sinusoid_condition_number"]' <<<"$out")" = None ] ||
  fail "a plain sinusoid is not singular: $out"
grep -q "^  kind: joint_fourier$" "$WORK/excite.yaml" || fail "the design is no joint_fourier trajectory"
echo "ok: identify design (condition number $cond)"

# The rig's way of working: up in Ready, every tick recorded, the excitation started by hand.
overlay "$WORK/sim.yaml" "$WORK/rig.yaml" run.autostart=false run.approach=smooth
start_daemon "$WORK/rig.yaml" --telemetry "$WORK/excite.csv"
out=$(ctl start --trajectory "$(realpath "$WORK/excite.yaml")") || fail "start --trajectory: $out"
wait_until 120 status_is 's["state"] == "Holding"' ||
  fail "the excitation did not end in Holding: $(field '["state"]') $(field '["fault"]')"
ctl stop --release >/dev/null || fail "stop --release"
wait_until 30 status_is 's["state"] == "Ready"' || fail "not Ready after the release"
stop_daemon  # a safe stop that flushes the telemetry
echo "ok: the excitation ran on the daemon and ended at rest"

# Fit from the daemon's own telemetry. The bounds here are twice the issue's (a loaded machine
# may drop a tick and split the run); the unit test holds the issue's bounds on 60 s.
out=$("$A" identify fit "$WORK/excite.csv" --out "$WORK/theta.yaml" --json 2>&1) || fail "identify fit: $out"
python3 - "$out" <<'EOF' || fail "the fit is off the plant's theta: $out"
import json, sys
d = json.loads(sys.argv[1])
true = [0.0480, 0.0037, 0.0033, 0.0161, 0.0220, 0.0162, 0.0070, 0.0071, 0.0571, 0.0067, 0.0554, 0.0105]
for k, (t, e) in enumerate(zip(true, d["theta"])):
    bound = 0.10 if k < 8 else 0.30
    if abs(e - t) > bound * t:
        sys.exit(f"theta_{k + 1}: {e} against {t}")
assert d["consistent"] and all(s > 0 for s in d["theta_std_error"])
# The residual check's figures on a daemon's run (informative: a loaded machine's late ticks
# may raise them; the unit tests hold the thresholds on the clean run).
print("figures: residual to floor", [round(j["residual"]["residual_to_floor"], 2) for j in d["joints"]],
      "warnings", d["warnings"])
EOF
grep -q "^  theta_std_error: \[" "$WORK/theta.yaml" || fail "the fragment has no standard errors"
echo "ok: identify fit recovers theta from the daemon's telemetry"

# Merge, check, reload live (model.theta is reloaded in Ready): the running configuration takes
# the identified theta.
"$A" identify merge "$WORK/theta.yaml" --merge-into "$WORK/rig.yaml" --out "$WORK/merged.yaml" >/dev/null ||
  fail "identify merge"
grep -q "^  # theta_1..theta_6 \[kg m V/N\]" "$WORK/merged.yaml" || fail "the merge lost the comments"
"$BIN/armctld" --check-config "$WORK/merged.yaml" >/dev/null || fail "the merged file does not check"
# The bench file's plant.theta defaulted to model.theta: pinned, so that the simulated arm
# stays. The rig's (Comedi) file has no simulated arm to keep: model.theta alone changes.
grep -q "^  theta: \[0.048, 0.0037, 0.0033," "$WORK/merged.yaml" || fail "plant.theta was not pinned"
"$A" identify merge "$WORK/theta.yaml" --merge-into "$SRC/config/rig.yaml" --out "$WORK/rig-merged.yaml" \
  >"$WORK/rig-merge.out" || fail "identify merge into config/rig.yaml"
! grep -q "plant.theta" "$WORK/rig-merge.out" || fail "a Comedi file's plant.theta was pinned: $(cat "$WORK/rig-merge.out")"
changed=$(diff "$SRC/config/rig.yaml" "$WORK/rig-merged.yaml" | grep -c '^>' || true)
[ "$changed" = 2 ] || fail "merging into config/rig.yaml changed $changed lines, not model.theta's 2"
first=$(sed -n 's/^  theta: \[\([^,]*\),.*/\1/p' "$WORK/theta.yaml")
grep -q "^  theta: \[$first," "$WORK/merged.yaml" || fail "the merged file lacks the fit's theta_1 $first"
start_daemon "$WORK/rig.yaml"
hash=$(field '["config_hash"]')
cp "$WORK/merged.yaml" "$WORK/rig.yaml"
out=$(ctl reload) || fail "reload of the merged configuration: $out"
wait_until 30 status_is "s['config_hash'] != '$hash'" || fail "the reload did not take: $out"
echo "ok: identify merge, --check-config and a live reload ($out)"
stop_daemon

# Validate on a circle the fit never saw: the predicted voltages and the re-simulated contour.
"$A" simulate --config "$WORK/merged.yaml" --duration 12 --telemetry "$WORK/circle.csv" >/dev/null ||
  fail "simulate the circle"
out=$("$A" identify validate --config "$WORK/merged.yaml" "$WORK/circle.csv" --json) ||
  fail "identify validate: $out"
python3 - "$out" <<'EOF' || fail "validation: $out"
import json, sys
d = json.loads(sys.argv[1])
assert max(d["voltage_nrmse"]) < 0.05, d["voltage_nrmse"]
rec, sim = d["recorded_contour_rms_m"], d["simulated_contour_rms_m"]
assert abs(rec - sim) < 0.1 * rec, (rec, sim)
assert d["compared_s"] > 8 and d["resimulation"] == ""  # 12 s less the approach and settle
EOF
echo "ok: identify validate on the circle"

# Refusals: a run at rest, a run with joint 2 still; a bad fragment; a missing file.
printf 'trajectory:\n  kind: joint_fourier\n  joint_fourier:\n    base_hz: 0.1\n    offset_deg: [45, 90]\n    sin_deg: [[%s], [0]]\n    cos_deg: [[0], [0]]\n' 0 >"$WORK/rest.yaml"
printf 'trajectory:\n  kind: joint_fourier\n  joint_fourier:\n    base_hz: 0.1\n    offset_deg: [45, 90]\n    sin_deg: [[%s], [0]]\n    cos_deg: [[0], [0]]\n' 40 >"$WORK/still.yaml"
for case in rest:"joint 1 does not move enough" still:"joint 2 does not move enough"; do
  name=${case%%:*}
  "$A" simulate --config "$WORK/sim.yaml" --trajectory "$WORK/$name.yaml" --approach smooth \
    --duration 25 --telemetry "$WORK/$name.csv" >/dev/null || fail "simulate $name"
  rc=0
  msg=$("$A" identify fit "$WORK/$name.csv" 2>&1) || rc=$?
  [ "$rc" -eq 1 ] || fail "identify fit on a $name run exited $rc: $msg"
  grep -q "${case#*:}" <<<"$msg" || fail "the $name refusal: $msg"
done
echo "ok: runs that cannot identify the model are refused with the reason"
printf 'model:\n  theta: [1, 2, 3]\n' >"$WORK/bad.yaml"
rc=0
msg=$("$A" identify merge "$WORK/bad.yaml" --merge-into "$WORK/sim.yaml" --out "$WORK/x.yaml" 2>&1) || rc=$?
[ "$rc" -eq 2 ] && grep -q "model.theta" <<<"$msg" || fail "a bad fragment: exit $rc: $msg"
rc=0
msg=$("$A" identify fit "$WORK/missing.csv" 2>&1) || rc=$?
[ "$rc" -eq 2 ] && grep -q "missing.csv" <<<"$msg" || fail "a missing run: exit $rc: $msg"
[ ! -e "$WORK/x.yaml" ] || fail "a refused merge wrote its output"
echo "identify: ok"
