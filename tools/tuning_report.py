#!/usr/bin/python3
"""The held-out comparison of docs/tuning.md: reads the robustness.csv of each held-out study (every controller on the
same samples) and prints, per controller, the median and the 90th percentile of the three target metrics over every
held-out flight pooled: rms position error over the last 10 s, peak error after the gust and recovery time (flights
with a gust; a flight that never recovered within the run counts as +inf). Quantiles: linear interpolation between
order statistics (helitrack::Quantile, numpy's default). Ends with one line per metric and statistic saying which
controller is lower, and exit 0 whatever the verdict (the verdict is reported, not enforced).

Usage: /usr/bin/python3 tools/tuning_report.py STUDY_DIR [STUDY_DIR ...]
"""
import csv
import math
import os
import sys

METRICS = [("rms_pos_error_last10s_m", "rms last 10 s [m]"),
           ("max_pos_error_after_gust_m", "peak after gust [m]"),
           ("recovery_time_s", "recovery [s]")]


def quantile(values, q):
    """helitrack::Quantile: v[floor(h)] + (h - floor(h)) (v[floor(h)+1] - v[floor(h)]), h = q (n - 1)."""
    v = sorted(values)
    if not v:
        return float("nan")
    h = q * (len(v) - 1)
    lo = int(math.floor(h))
    hi = min(lo + 1, len(v) - 1)
    if v[lo] == math.inf or v[hi] == math.inf:
        return math.inf if h - lo > 0 or v[lo] == math.inf else v[lo]
    return v[lo] + (h - lo) * (v[hi] - v[lo])


def read(dirs):
    values = {}  # controller -> metric -> list
    scenarios = []
    for d in dirs:
        path = os.path.join(d, "robustness.csv")
        try:
            f = open(path, newline="")
        except OSError as e:
            sys.exit(f"tuning_report: cannot read {path}: {e.strerror}")
        with f:
            rows = list(csv.DictReader(f))
        if not rows or any(k not in rows[0] for k, _ in METRICS):
            sys.exit(f"tuning_report: {path}: not a robustness.csv with {', '.join(k for k, _ in METRICS)}")
        scenarios.append(os.path.basename(os.path.normpath(d)))
        for r in rows:
            if r["failed"] == "1":  # a failed flight is worse than any figure
                for k, _ in METRICS:
                    values.setdefault(r["controller"], {}).setdefault(k, []).append(math.inf)
                continue
            for k, _ in METRICS:
                if r[k] != "":
                    values.setdefault(r["controller"], {}).setdefault(k, []).append(float(r[k]))
    return values, scenarios


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    values, scenarios = read(argv[1:])
    controllers = list(values)
    print(f"Held-out studies: {', '.join(scenarios)}\n")
    print("| controller | " + " | ".join(f"{label} median | {label} p90" for _, label in METRICS) + " | flights |")
    print("|---|" + "---|---|" * len(METRICS) + "---|")
    for c in controllers:
        cells = []
        for k, _ in METRICS:
            v = values[c].get(k, [])
            cells += [f"{quantile(v, 0.5):.4g}", f"{quantile(v, 0.9):.4g}"]
        n = len(values[c].get(METRICS[0][0], []))
        print(f"| {c} | " + " | ".join(cells) + f" | {n} |")
    if len(controllers) >= 2:
        print()
        for k, label in METRICS:
            for name, q in (("median", 0.5), ("p90", 0.9)):
                ranked = sorted(controllers, key=lambda c: quantile(values[c].get(k, []), q))
                best = ranked[0]
                print(f"{label} {name}: lowest {best} ({quantile(values[best].get(k, []), q):.4g}) against " +
                      ", ".join(f"{c} {quantile(values[c].get(k, []), q):.4g}" for c in ranked[1:]))


if __name__ == "__main__":
    main(sys.argv)
