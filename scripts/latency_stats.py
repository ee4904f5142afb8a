"""Wake-up latency statistics shared by scripts/latency-vs-cyclictest and scripts/soak.

Both tools' latencies are read as 1 us histograms and reduced with the same percentile rule,
the one armctld's TimingHistogram uses, so that the two columns compare directly.
"""
import csv
import math

PERCENTILES = (("p50", 0.5), ("p99", 0.99), ("p99.9", 0.999))


def percentiles(hist, overflow_max):
    """hist: {us_bin: count}; the bin where the cumulative count first reaches the rank,
    the rule armctld's TimingHistogram uses. Returns ({name: us}, samples)."""
    total = sum(hist.values())
    out = {}
    for name, f in PERCENTILES:
        rank = math.ceil(f * total - 1e-9)
        cum = 0
        out[name] = overflow_max
        for b in sorted(hist):
            cum += hist[b]
            if cum >= rank:
                out[name] = b
                break
    return out, total


def cyclictest_histogram(path):
    """cyclictest --histogram output: "bin count" lines, then "# Max Latencies: N" [us] and
    "# Histogram Overflows: N" (samples beyond the last bin). The overflows are counted at the
    maximum, so that they stay in the total and rank as the largest samples.
    Returns ({us_bin: count}, max_us)."""
    hist, max_us, overflows = {}, None, 0
    for line in open(path):
        if line.startswith("#"):
            if "Max Latenc" in line:
                max_us = int(line.split(":")[1].split()[0])
            elif "Histogram Overflows" in line:
                overflows = int(line.split(":")[1].split()[0])
            continue
        parts = line.split()
        if len(parts) >= 2 and parts[0].isdigit():
            n = int(parts[1])
            if n:
                hist[int(parts[0])] = n
    if overflows and max_us is not None:
        hist[max_us] = hist.get(max_us, 0) + overflows
    return hist, max_us


def telemetry_histogram(path, first_tick=None, last_tick=None):
    """armctld's per-tick wake_latency_us column binned to whole microseconds, optionally only
    for ticks in [first_tick, last_tick]. Returns ({us_bin: count}, max_us)."""
    hist, max_us = {}, None
    for r in csv.DictReader(open(path)):
        if first_tick is not None or last_tick is not None:
            k = int(r["tick"])
            if (first_tick is not None and k < first_tick) or (last_tick is not None and k > last_tick):
                continue
        v = float(r["wake_latency_us"])
        b = int(v)
        hist[b] = hist.get(b, 0) + 1
        max_us = v if max_us is None else max(max_us, v)
    return hist, max_us


def ratio(a, c):
    return a / c if c else float("nan")
