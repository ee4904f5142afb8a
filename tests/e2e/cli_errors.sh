#!/usr/bin/env bash
# End-to-end: `armctl simulate` as a user would run it. Every mistake exits 2 with one line on
# stderr that names the file, key or flag (no stack trace, no abort); a good run prints one JSON
# object, and --telemetry writes one CSV row per tick.
#   bash cli_errors.sh BIN_DIR SOURCE_DIR
set -uo pipefail
BIN=$1
SRC=$2
. "$SRC/tests/e2e/lib/daemon.sh"
ARMCTL=$BIN/armctl
CONFIG=$SRC/config/sim.yaml

[ -x "$ARMCTL" ] || fail "$ARMCTL is not an executable"
[ -f "$CONFIG" ] || fail "$CONFIG is missing"

# expect_usage_error NAME NEEDLE ARGS...: exit status 2, empty stdout, exactly one stderr line
# containing NEEDLE, and nothing that looks like a crash.
expect_usage_error() {
  local name=$1 needle=$2
  shift 2
  "$ARMCTL" "$@" >"$WORK/out" 2>"$WORK/err"
  local rc=$?
  local lines
  lines=$(wc -l <"$WORK/err")
  [ "$rc" -eq 2 ] || fail "$name: exit status $rc, expected 2 (stderr: $(head -c 300 "$WORK/err"))"
  [ "$lines" -eq 1 ] || fail "$name: $lines lines on stderr, expected 1: $(head -c 600 "$WORK/err")"
  grep -qF -- "$needle" "$WORK/err" || fail "$name: stderr does not name '$needle': $(cat "$WORK/err")"
  if grep -qiE 'terminate called|abort|core dumped|segmentation|what\(\)|stack|backtrace' "$WORK/err"; then
    fail "$name: looks like a crash: $(cat "$WORK/err")"
  fi
  [ ! -s "$WORK/out" ] || fail "$name: unexpected output on stdout: $(head -c 300 "$WORK/out")"
  echo "ok: $name -> $(cat "$WORK/err")"
}

# --- Mistakes ----------------------------------------------------------------------------------
expect_usage_error "missing config file" "$WORK/no-such.yaml" \
  simulate --config "$WORK/no-such.yaml"

# Numbers are decimal: strtod would take 0x10 as 16, inf and nan.
expect_usage_error "hexadecimal duration" "--duration: expected a positive number of seconds, got '0x10'" \
  simulate --config "$CONFIG" --duration 0x10
expect_usage_error "infinite duration" "--duration: expected a positive number of seconds, got 'inf'" \
  simulate --config "$CONFIG" --duration inf
# A short --duration with the default settle time is the duration's fault, not --settle's.
expect_usage_error "duration within the default settle" "--duration: 1 s leaves nothing after the default settle time of 2 s" \
  simulate --config "$CONFIG" --duration 1
expect_usage_error "settle past the duration" "--settle: expected less than --duration (1 s), got 1.5 s" \
  simulate --config "$CONFIG" --duration 1 --settle 1.5
# A directory or a FIFO as a file: named for what it is, never read or waited on.
expect_usage_error "report of a directory" "$WORK: telemetry is a directory, not a regular file" \
  report "$WORK" --out "$WORK/rep"
mkfifo "$WORK/fifo.csv"
expect_usage_error "report of a FIFO" "$WORK/fifo.csv: telemetry is a FIFO, not a regular file" \
  report "$WORK/fifo.csv" --out "$WORK/rep"

# A full disk (/dev/full fails every write): the run fails naming the file and the reason
# instead of leaving a truncated CSV behind as if it were whole.
expect_usage_error "telemetry on a full disk" "/dev/full: telemetry write failed: No space left on device" \
  simulate --config "$CONFIG" --duration 1 --settle 0.5 --telemetry /dev/full

printf 'loop:\n  period_s: 0.001\n  priority: [80\n' >"$WORK/malformed.yaml"
expect_usage_error "malformed YAML" "$WORK/malformed.yaml:4:1:" \
  simulate --config "$WORK/malformed.yaml"
grep -qF "YAML syntax error" "$WORK/err" || fail "malformed YAML: message does not say so"

overlay "$CONFIG" "$WORK/badgain.yaml" 'controller.synthetic_velocity.Kp=[-1, 0.8]'
KP_LINE=$(python3 "$E2E_LIB/overlay.py" --line "$WORK/badgain.yaml" controller.synthetic_velocity.Kp) ||
  fail "no controller.synthetic_velocity.Kp in $WORK/badgain.yaml"
expect_usage_error "invalid key value" \
  "$WORK/badgain.yaml:$KP_LINE:9: controller.synthetic_velocity.Kp: expected 2 positive numbers" \
  simulate --config "$WORK/badgain.yaml"

expect_usage_error "unknown controller" "--controller" \
  simulate --config "$CONFIG" --controller pid
grep -qF "'pid'" "$WORK/err" || fail "unknown controller: the bad value is not quoted back"

expect_usage_error "zero duration" "--duration" simulate --config "$CONFIG" --duration 0
expect_usage_error "negative duration" "--duration" simulate --config "$CONFIG" --duration -1
expect_usage_error "non-numeric duration" "--duration" simulate --config "$CONFIG" --duration soon

expect_usage_error "unknown flag" "--bogus" simulate --config "$CONFIG" --bogus
expect_usage_error "missing flag value" "--duration" simulate --config "$CONFIG" --duration
expect_usage_error "no --config" "--config" simulate --json
expect_usage_error "unknown command" "frobnicate" frobnicate

# --- A good run with --json and --telemetry --------------------------------------------------
CSV=$WORK/run.csv
"$ARMCTL" simulate --config "$CONFIG" --duration 0.5 --settle 0.1 --json --telemetry "$CSV" \
  >"$WORK/json" 2>"$WORK/err"
rc=$?
[ "$rc" -eq 0 ] || fail "valid run: exit status $rc: $(cat "$WORK/err")"
[ ! -s "$WORK/err" ] || fail "valid run: unexpected stderr: $(head -c 300 "$WORK/err")"

python3 - "$WORK/json" "$CSV" <<'EOF' || fail "valid run: JSON or telemetry check failed"
import json
import sys

import telemetry

text = open(sys.argv[1]).read()
lines = [l for l in text.splitlines() if l.strip()]
assert len(lines) == 1, f"expected one line of JSON, got {len(lines)}: {text[:300]!r}"
obj = json.loads(lines[0])  # exactly one object: json.loads rejects trailing data
assert isinstance(obj, dict), f"not a JSON object: {obj!r}"
required = ["controller", "duration_s", "settle_s", "counts_per_rev", "contour_pp_m",
            "contour_rms_m", "max_abs_u_V", "ticks"]
missing = [k for k in required if k not in obj]
assert not missing, f"missing keys {missing} in {sorted(obj)}"
assert obj["controller"] == "synthetic-velocity", obj["controller"]
assert obj["duration_s"] == 0.5 and obj["settle_s"] == 0.1, obj
assert obj["counts_per_rev"] == 2000, obj["counts_per_rev"]
for k in ["contour_pp_m", "contour_rms_m", "max_abs_u_V"]:
    assert isinstance(obj[k], (int, float)) and obj[k] >= 0.0, (k, obj[k])
assert obj["max_abs_u_V"] <= 10.0, obj["max_abs_u_V"]
assert isinstance(obj["ticks"], int) and obj["ticks"] == 501, obj["ticks"]  # ticks 0..500
extra = sorted(set(obj) - set(required))
print(f"ok: JSON object with keys {required}" + (f" (and {extra})" if extra else ""))

header, body = telemetry.cells(sys.argv[2])
want = ["t", "q1", "q2", "y1", "y2", "yd1", "yd2", "u1", "u2", "ec", "omega_d1", "omega_d2",
        "theta1", "theta2", "xi1", "xi2"]
absent = [c for c in want if c not in header]
assert not absent, f"telemetry header lacks {absent}: {header}"
assert len(body) == obj["ticks"], f"{len(body)} telemetry rows for {obj['ticks']} ticks"
assert all(len(r) == len(header) for r in body), "ragged telemetry rows"
t = [float(r[header.index("t")]) for r in body]
assert abs(t[-1] - 0.5) < 1e-9, f"last row at t = {t[-1]}"
assert all(b > a for a, b in zip(t, t[1:])), "t is not increasing"
u = [abs(float(r[header.index(c)])) for r in body for c in ("u1", "u2")]
assert max(u) <= 10.0, max(u)
print(f"ok: telemetry {len(body)} rows, header has {want}")
EOF

# The --json output is the same run as the table (deterministic).
"$ARMCTL" simulate --config "$CONFIG" --duration 0.5 --settle 0.1 --json >"$WORK/json2" 2>/dev/null
cmp -s "$WORK/json" "$WORK/json2" || fail "two identical runs printed different JSON"
echo "all CLI checks passed"
