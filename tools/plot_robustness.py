#!/usr/bin/python3
"""Figures of a `helitrack robustness` study.

Usage: /usr/bin/python3 tools/plot_robustness.py RESULTS_DIR
  (RESULTS_DIR holds robustness.csv and robustness.json). Writes robustness_cdf (the empirical distribution of the
  rms position error over the last 10 s and of the peak error after the gust, one curve per controller; failed
  flights count as infinite) and robustness_scatter (each metric against the factor of the first scaled setting)
  as PNG and PDF into RESULTS_DIR. Needs Debian's python3-matplotlib.
"""
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_run import plt, run_guarded, save  # noqa: E402

METRICS = [("rms_pos_error_last10s_m", "rms position error, last 10 s [m]"),
           ("max_pos_error_after_gust_m", "peak position error after the gust [m]")]


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    out_dir = argv[1]
    csv_path, json_path = os.path.join(out_dir, "robustness.csv"), os.path.join(out_dir, "robustness.json")
    for path in (csv_path, json_path):
        if not os.path.isfile(path):
            sys.exit(f"plot_robustness.py: missing {path} (run `helitrack robustness ... --out {out_dir}` first)")
    with open(json_path) as f:
        study = json.load(f)
    rows = {}
    with open(csv_path, newline="") as f:
        reader = csv.DictReader(f)
        if not reader.fieldnames:
            sys.exit(f"plot_robustness.py: {csv_path} is empty")
        factor_columns = [c for c in reader.fieldnames if c.endswith("_factor")]
        for row in reader:
            rows.setdefault(row["controller"], []).append(row)

    def value(row, key):
        if row["failed"] == "1":
            return math.inf
        return None if row[key] == "" else float(row[key])  # empty: the metric does not apply (no gust)

    # A study without a gust has no peak after it: only the panels of metrics some flight has.
    metrics = [(k, label) for k, label in METRICS
               if any(value(r, k) is not None and math.isfinite(value(r, k)) for rs in rows.values() for r in rs)]
    if not metrics:
        sys.exit(f"plot_robustness.py: {csv_path} has no completed flight to draw")
    title = f"{study['scenario']}: {study['samples']} samples, seed {study['seed']}"
    fig, axes = plt.subplots(1, len(metrics), figsize=(6 * len(metrics), 4.5), squeeze=False)
    axes = axes[0]
    for ax, (key, label) in zip(axes, metrics):
        for name, rs in rows.items():
            values = sorted(v for v in (value(r, key) for r in rs) if v is not None)
            finite = [v for v in values if math.isfinite(v)]
            if not finite:
                continue
            fraction = [(i + 1) / len(values) for i in range(len(finite))]
            ax.step(finite, fraction, where="post", label=f"{name} ({len(values) - len(finite)} failed)")
        ax.set_xlabel(label)
        ax.set_ylabel("fraction of samples")
        ax.set_xscale("log")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="lower right")
    fig.suptitle(title)
    save(fig, out_dir, "robustness_cdf")

    if factor_columns:
        first = factor_columns[0]
        fig, axes = plt.subplots(1, len(metrics), figsize=(6 * len(metrics), 4.5), squeeze=False)
        axes = axes[0]
        for ax, (key, label) in zip(axes, metrics):
            for name, rs in rows.items():
                points = [(float(r[first]), value(r, key)) for r in rs if value(r, key) is not None]
                ax.scatter([x for x, _ in points], [y for _, y in points], s=14, label=name)
            ax.set_xlabel(first)
            ax.set_ylabel(label)
            ax.set_yscale("log")
            ax.grid(True, alpha=0.3)
        axes[0].legend(loc="best")
        fig.suptitle(title)
        save(fig, out_dir, "robustness_scatter")
    print(f"figures: {out_dir}/robustness_cdf.png, {out_dir}/robustness_scatter.png (and .pdf)")


if __name__ == "__main__":
    run_guarded(main, sys.argv)
