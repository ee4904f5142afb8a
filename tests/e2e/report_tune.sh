#!/usr/bin/env bash
# End-to-end: `armctl report` and `armctl tune` as a user runs them.
#  - report's metrics of a run equal `armctl simulate --json` of the same run (to the CSV's
#    printing precision); its PNGs are valid, of the requested size, and differ between runs;
#    a daemon run gets the latency and execution figures and the summary's counters;
#  - tune ranks a tiny grid identically on 1 and 2 threads, rejects a saturating grid with the
#    reason, and its fragment merged into a copy of config/sim.yaml passes
#    `armctld --check-config` and is taken by `armctl reload` on a running daemon.
#   bash report_tune.sh BIN_DIR SOURCE_DIR
# ctest-timeout: 900
# (for a hang only: a sanitizer build on a slow, loaded machine can approach the default 300 s)
set -uo pipefail
BIN=$1
SRC=$2
ARMCTL=$BIN/armctl
. "$SRC/tests/e2e/lib/daemon.sh"
ok() { echo "ok: $*"; }

command -v gnuplot >/dev/null || fail "gnuplot is not installed (scripts/setup)"
# Shared, noisy machines: a burst of overruns must not fault the daemon runs here.
bench_config "$WORK/sim.yaml"

# ---- report: metrics equal simulate --json ---------------------------------------------------
"$ARMCTL" simulate --config "$WORK/sim.yaml" --json --settle 2 --telemetry "$WORK/sv.csv" >"$WORK/sv.json" ||
  fail "simulate (synthetic velocity)"
"$ARMCTL" simulate --config "$WORK/sim.yaml" --controller inverse-dynamics --json \
  --telemetry "$WORK/id.csv" >"$WORK/id.json" || fail "simulate (inverse dynamics)"
"$ARMCTL" report "$WORK/sv.csv" "$WORK/id.csv" --out "$WORK/rep" --size 800x600 >"$WORK/rep.out" 2>"$WORK/rep.err" ||
  fail "report exited $?: $(cat "$WORK/rep.err")"
python3 - "$WORK" <<'PY' && ok "report metrics equal simulate --json" || fail "report metrics differ from simulate --json"
import json, sys, os
w = sys.argv[1]
rep = json.load(open(os.path.join(w, "rep/report.json")))
runs = {r["label"]: r for r in rep["runs"]}
for label, ctrl in (("sv", "synthetic-velocity"), ("id", "inverse-dynamics")):
    sim = json.load(open(os.path.join(w, label + ".json")))
    r = runs[label]
    assert r["controller"] == ctrl, (label, r["controller"])
    assert r["settle_s"] == sim["settle_s"]
    # ec and etrack are printed with 9 significant digits in the CSV, u with 6: the metrics agree
    # to that.
    for key, tol in (("contour_pp_m", 1e-10), ("contour_rms_m", 1e-10), ("track_max_m", 1e-10),
                     ("track_rms_m", 1e-10)):
        assert abs(r[key] - sim[key]) <= tol, (label, key, r[key], sim[key])
    assert abs(r["max_abs_u_V"] - sim["max_abs_u_V"]) <= 5e-6 * sim["max_abs_u_V"], label
    assert r["rows"] == sim["ticks"], (r["rows"], sim["ticks"])
    assert r["fault"] == sim["fault"] == "none"
    print(f"  {label}: p-p {r['contour_pp_m']:.9g} (simulate {sim['contour_pp_m']:.9g}), "
          f"rms {r['contour_rms_m']:.9g} (simulate {sim['contour_rms_m']:.9g})")
PY
for f in report.md report.json plots.gp; do
  [ -s "$WORK/rep/$f" ] || fail "report did not write $f"
done
grep -q '!\[contour.png\](contour.png)' "$WORK/rep/report.md" || fail "report.md does not show contour.png"

# ---- report: the PNGs --------------------------------------------------------------------------
png_check() {  # png_check WIDTH HEIGHT FILE...: PNG signature, IHDR first, that size
  python3 - "$@" <<'PY'
import struct, sys
w, h = int(sys.argv[1]), int(sys.argv[2])
for path in sys.argv[3:]:
    b = open(path, "rb").read()
    assert b[:8] == b"\x89PNG\r\n\x1a\n", (path, "no PNG signature")
    length, kind = struct.unpack(">I4s", b[8:16])
    assert kind == b"IHDR" and length == 13, (path, kind)
    pw, ph = struct.unpack(">II", b[16:24])
    assert (pw, ph) == (w, h), (path, pw, ph)
    assert b[-8:-4] == b"IEND", (path, "truncated")
    assert len(b) > 5000, (path, "suspiciously small", len(b))
PY
}
FIGS=(contour.png sv-path.png sv-errors.png sv-voltages.png id-path.png id-errors.png id-voltages.png)
paths=()
for f in "${FIGS[@]}"; do paths+=("$WORK/rep/$f"); done
png_check 800 600 "${paths[@]}" && ok "${#FIGS[@]} PNGs, 800x600" || fail "PNG check"
[ ! -e "$WORK/rep/sv-latency.png" ] || fail "a simulate run got a latency figure"

# The same figure of two different runs (same label, so the same titles) must differ.
"$ARMCTL" simulate --config "$WORK/sim.yaml" --counts-per-rev 8000 --telemetry "$WORK/sv8000.csv" >/dev/null ||
  fail "simulate 8000"
"$ARMCTL" report "$WORK/sv.csv" --labels run --out "$WORK/a" >/dev/null 2>&1 || fail "report a"
"$ARMCTL" report "$WORK/sv8000.csv" --labels run --out "$WORK/b" >/dev/null 2>&1 || fail "report b"
for f in run-path.png run-errors.png run-voltages.png contour.png; do
  png_check 960 640 "$WORK/a/$f" "$WORK/b/$f" || fail "$f is not a 960x640 PNG"
  if cmp -s "$WORK/a/$f" "$WORK/b/$f"; then fail "$f is the same for 2000 and 8000 counts/rev"; fi
done
ok "figures differ between two runs"

# Usage errors: exit 2, one line.
"$ARMCTL" report "$WORK/sv.csv" >/dev/null 2>"$WORK/err"
[ $? -eq 2 ] && grep -q -- "--out" "$WORK/err" || fail "report without --out: $(cat "$WORK/err")"
"$ARMCTL" report "$WORK/sim.yaml" --out "$WORK/x" >/dev/null 2>"$WORK/err"
[ $? -eq 2 ] && grep -q "not an armctl telemetry file" "$WORK/err" || fail "report of a non-CSV: $(cat "$WORK/err")"
ARMCTL_GNUPLOT=/nonexistent/gnuplot "$ARMCTL" report "$WORK/sv.csv" --out "$WORK/nogp" >/dev/null 2>"$WORK/err"
[ $? -eq 1 ] && grep -q "not found" "$WORK/err" && [ -s "$WORK/nogp/report.json" ] ||
  fail "missing gnuplot: $(cat "$WORK/err")"
ok "report usage errors"

# ---- a daemon run: timing figures and the summary's counters ---------------------------------
"$BIN/armctld" --config "$WORK/sim.yaml" --duration 3 --telemetry "$WORK/d.csv" \
  --summary "$WORK/d.json" >"$WORK/d.out" 2>&1 || fail "armctld run: $(tail -5 "$WORK/d.out")"
"$ARMCTL" report "$WORK/d.csv" "$WORK/sv.csv" --labels daemon,sim --summary "$WORK/d.json" \
  --out "$WORK/drep" >/dev/null 2>"$WORK/err" || fail "report of a daemon run: $(cat "$WORK/err")"
png_check 960 640 "$WORK/drep/daemon-latency.png" "$WORK/drep/daemon-exec.png" || fail "daemon PNGs"
python3 - "$WORK" <<'PY' && ok "daemon run: timing from the CSV and the summary" || fail "daemon run metrics"
import csv, json, math, sys
w = sys.argv[1]
rep = json.load(open(w + "/drep/report.json"))
d = rep["runs"][0]
s = json.load(open(w + "/d.json"))
t = d["timing_from_csv"]
assert d["source"] == "armctld" and "daemon-latency.png" in d["figures"]
assert d["daemon_summary"]["overruns"] == s["overruns"]
assert d["daemon_summary"]["telemetry_dropped"] == s["telemetry_dropped"]
# Every tick reached the CSV: the histograms are the daemon's, bin for bin.
if s["telemetry_rows"] == s["ticks_run"] and s["telemetry_dropped"] == 0:
    for k in ("wake_latency_us", "exec_us"):
        # Equal, except that a percentile beyond the histogram's range is the maximum itself,
        # which the CSV holds as a float (7 digits) and the summary as a double.
        for q in ("p50", "p99", "p999", "samples"):
            assert math.isclose(t[k][q], s[k][q], rel_tol=1e-6), (k, q, t[k][q], s[k][q])
    # The daemon's overrun is a tick with latency + exec >= T, the same rule as the CSV's, and
    # every period it skips is a gap right after that row.
    assert t["overrun_rows"] == s["overruns"], (t["overrun_rows"], s["overruns"])
    # ... except the periods skipped after the last row, which no later row shows.
    last = list(csv.DictReader(open(w + "/d.csv")))[-1]
    last_overran = round(float(last["wake_latency_us"]) * 1e3) + round(float(last["exec_us"]) * 1e3) >= 1e6
    if last_overran:
        assert t["missing_after_overrun"] <= s["missed_periods"], (t, s["missed_periods"])
    else:
        assert t["missing_after_overrun"] == s["missed_periods"], (t, s["missed_periods"])
    assert t["missing_other"] == 0, t
else:
    # Rows lost to a full ring hide overruns; lost rows also make gaps of their own.
    assert t["overrun_rows"] <= s["overruns"], (t["overrun_rows"], s["overruns"])
# The daemon's writer uses the same ContourStats with the same 2 s settle time.
assert abs(d["contour_pp_m"] - s["contour_pp_m"]) <= 1e-10, (d["contour_pp_m"], s["contour_pp_m"])
print(f"  overruns {s['overruns']} (CSV {t['overrun_rows']}), missed {s['missed_periods']} (CSV {t['missing_after_overrun']}), "
      f"latency p99 {t['wake_latency_us']['p99']} us")
PY

# ---- tune: deterministic ranking -------------------------------------------------------------
GRID="Ko=4|6|8,Ki=6|8"
"$ARMCTL" tune --config "$WORK/sim.yaml" --grid "$GRID" --duration 4 --jobs 1 --json --top 6 \
  >"$WORK/t1.json" 2>"$WORK/t1.err" || fail "tune --jobs 1: $(cat "$WORK/t1.err")"
"$ARMCTL" tune --config "$WORK/sim.yaml" --grid "$GRID" --duration 4 --jobs 2 --json --top 6 \
  >"$WORK/t2.json" 2>"$WORK/t2.err" || fail "tune --jobs 2: $(cat "$WORK/t2.err")"
python3 - "$WORK" <<'PY' && ok "tune ranking deterministic on 1 and 2 threads" || fail "tune ranking"
import json, sys
w = sys.argv[1]
a, b = (json.load(open(f"{w}/t{n}.json")) for n in (1, 2))
assert a["jobs"] == 1 and b["jobs"] == 2
assert a["ranking"] == b["ranking"], (a["ranking"], b["ranking"])
assert a["rejected"] == b["rejected"]
assert a["sets"] == 6 and len(a["ranking"]) + len(a["rejected"]) == 6
pp = [r["worst_pp_m"] for r in a["ranking"]]
assert pp == sorted(pp), pp
print("  best:", a["ranking"][0]["gains"], a["ranking"][0]["worst_pp_m"])
PY
grep -q "tune: .* runs (100 %)" "$WORK/t1.err" || fail "no plain progress lines on a non-terminal: $(cat "$WORK/t1.err")"

# ---- tune: a saturating grid is rejected with the reason --------------------------------------
"$ARMCTL" tune --config "$WORK/sim.yaml" --grid "Ko=12|14" --duration 3 --out "$WORK/none.yaml" \
  >"$WORK/sat.out" 2>"$WORK/sat.err"
rc=$?
[ "$rc" -eq 1 ] || fail "a grid that only saturates exited $rc, expected 1"
grep -q "saturates the D/A on the nominal plant: |u1| reaches 10.000 V >= limit 10 V" "$WORK/sat.out" ||
  fail "no saturation reason: $(cat "$WORK/sat.out")"
grep -q "every gain set was rejected" "$WORK/sat.err" || fail "no final message: $(cat "$WORK/sat.err")"
[ ! -e "$WORK/none.yaml" ] || fail "a fragment was written although every set was rejected"
ok "saturating grid rejected: $(grep -m1 'saturates' "$WORK/sat.out" | sed 's/^ *//')"

# ---- tune: fragment, merge, check-config, reload ----------------------------------------------
"$ARMCTL" tune --config "$WORK/sim.yaml" --grid "Ko=5|7,Ki=9" --duration 4 --mismatch 0.1 \
  --out "$WORK/best.yaml" --quiet >"$WORK/best.out" 2>&1 || fail "tune --out: $(cat "$WORK/best.out")"
grep -q "^controller:" "$WORK/best.yaml" && grep -q "^  synthetic_velocity:" "$WORK/best.yaml" &&
  grep -q "^    Ko: \[" "$WORK/best.yaml" || fail "fragment layout: $(cat "$WORK/best.yaml")"
"$ARMCTL" tune --fragment "$WORK/best.yaml" --merge-into "$WORK/sim.yaml" --out "$WORK/merged.yaml" \
  >/dev/null || fail "tune --fragment --merge-into"
"$BIN/armctld" --check-config "$WORK/merged.yaml" >/dev/null || fail "armctld --check-config rejected the merged config"
"$ARMCTL" tune --config "$WORK/sim.yaml" --grid "Ko=5|7,Ki=9" --duration 4 --mismatch 0.1 --quiet \
  --merge-into "$WORK/sim.yaml" --out "$WORK/merged2.yaml" >/dev/null 2>&1 || fail "tune --merge-into"
cmp -s "$WORK/merged.yaml" "$WORK/merged2.yaml" || fail "tune --merge-into and --fragment differ"
python3 - "$WORK" <<'PY' && ok "merged config carries the fragment's gains" || fail "merged gains"
import sys, re
w = sys.argv[1]
frag = open(w + "/best.yaml").read()
merged = open(w + "/merged.yaml").read()
orig = open(w + "/sim.yaml").read()
want = dict(re.findall(r"^    (Kp|Ki|A|Ko): (\[.*\])$", frag, re.M))
assert set(want) == {"Kp", "Ki", "A", "Ko"}, want
sv = merged[merged.index("  synthetic_velocity:"):merged.index("  inverse_dynamics:")]
for k, v in want.items():
    assert re.search(rf"^    {k}: {re.escape(v)}", sv, re.M), (k, v, sv)
changed = [a for a, b in zip(orig.splitlines(), merged.splitlines()) if a != b]
assert len(orig.splitlines()) == len(merged.splitlines()) and len(changed) <= 4, changed
PY

# The merged file, reloaded into a running daemon, is taken.
DAEMON_OUT=$WORK/r.out
DAEMON_LOG=$WORK/r.err
start_daemon "$WORK/sim.yaml" --duration 30
sleep 0.3
"$ARMCTL" reload "$WORK/merged.yaml" --socket "$SOCK" >"$WORK/reload.out" 2>&1 ||
  fail "armctl reload of the merged config: $(cat "$WORK/reload.out")"
sleep 0.3
"$ARMCTL" status --json --socket "$SOCK" >"$WORK/status.json" || fail "status"
python3 - "$WORK" <<'PY' && ok "armctl reload took the tuned gains" || fail "reloaded gains"
import json, re, sys
w = sys.argv[1]
s = json.load(open(w + "/status.json"))
frag = open(w + "/best.yaml").read()
ko = json.loads(re.search(r"^    Ko: (\[.*\])$", frag, re.M).group(1))
assert s["config_version"] >= 2, s["config_version"]
assert [round(x, 9) for x in s["gains"]["Ko"]] == [round(x, 9) for x in ko], (s["gains"], ko)
PY
stop_daemon

# ---- tune: usage errors ----------------------------------------------------------------------
expect2() {
  local name=$1 needle=$2
  shift 2
  "$ARMCTL" "$@" >"$WORK/out" 2>"$WORK/err"
  local rc=$?
  [ "$rc" -eq 2 ] && [ "$(wc -l <"$WORK/err")" -eq 1 ] && grep -qF -- "$needle" "$WORK/err" ||
    fail "$name: rc $rc, stderr: $(cat "$WORK/err")"
}
expect2 "unknown gain" "not a gain of synthetic-velocity" tune --config "$WORK/sim.yaml" --grid "Kv=1"
expect2 "no grid" "--grid" tune --config "$WORK/sim.yaml"
expect2 "A too large" "A T < 2" tune --config "$WORK/sim.yaml" --grid "A=2500"
expect2 "bad jobs" "--jobs" tune --config "$WORK/sim.yaml" --grid "Ko=8" --jobs 0
expect2 "merge without out" "--out" tune --config "$WORK/sim.yaml" --grid "Ko=8" --merge-into "$WORK/sim.yaml"
expect2 "bad mismatch" "--mismatch" tune --config "$WORK/sim.yaml" --grid "Ko=8" --mismatch 1.5
ok "tune usage errors"
echo "all report/tune checks passed"
