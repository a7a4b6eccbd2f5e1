#!/usr/bin/python3
"""Two `helitrack robustness` studies of the same samples, side by side (docs/robustness.md, "Gusts from every side").

Usage: /usr/bin/python3 tools/paired_studies.py STUDY_A STUDY_B
  Per controller: the peak error after the gust and the recovery time in each study (median / p90, helitrack's
  quantile: linear interpolation between order statistics), and the ratio A / B of the peaks sample by sample
  (min / median / p90 / max), as a Markdown table. The studies must have the same controllers and samples; exits
  naming what differs.
"""
import csv
import os
import sys


def quantile(values, p):
    v = sorted(values)
    h = (len(v) - 1) * p
    i = int(h)
    return v[i] if i + 1 >= len(v) else v[i] + (h - i) * (v[i + 1] - v[i])


def load(study):
    path = os.path.join(study, "robustness.csv")
    if not os.path.isfile(path):
        sys.exit(f"paired_studies.py: missing {path}")
    rows = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            rows.setdefault(row["controller"], []).append(row)
    return rows


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    a, b = load(sys.argv[1]), load(sys.argv[2])
    if list(a) != list(b) or any(len(a[c]) != len(b[c]) for c in a):
        sys.exit("paired_studies.py: the studies have other controllers or sample counts")
    print("| controller | peak A: median / p90 [m] | peak B: median / p90 [m] | recovery A: median / p90 [s] | "
          "recovery B: median / p90 [s] | peak A / B: min / median / p90 / max |")
    print("|---|---|---|---|---|---|")
    for c in a:
        peak = [[float(r["max_pos_error_after_gust_m"]) for r in s[c]] for s in (a, b)]
        recovery = [[float(r["recovery_time_s"]) for r in s[c]] for s in (a, b)]
        ratio = [x / y for x, y in zip(*peak)]
        cells = [f"{quantile(v, 0.5):.3f} / {quantile(v, 0.9):.3f}" for v in peak]
        cells += [f"{quantile(v, 0.5):.2f} / {quantile(v, 0.9):.2f}" for v in recovery]
        cells.append(f"{min(ratio):.2f} / {quantile(ratio, 0.5):.2f} / {quantile(ratio, 0.9):.2f} / {max(ratio):.2f}")
        print(f"| {c} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
