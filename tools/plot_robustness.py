#!/usr/bin/python3
"""Figures of a `helitrack robustness` study.

Usage: /usr/bin/python3 tools/plot_robustness.py RESULTS_DIR
  (RESULTS_DIR holds robustness.csv and robustness.json). Writes robustness_cdf (the empirical distribution of the
  rms position error over the last 10 s and of the peak error after the gust, one curve per controller; failed
  flights count as infinite) and robustness_scatter (each metric against each scaled factor and drawn value: one row
  of panels per `*_factor` or `*_drawn` column of robustness.csv, one column per metric) as PNG and PDF into RESULTS_DIR. Needs Debian's
  python3-matplotlib.
"""
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_run import plt, run_guarded, save  # noqa: E402
from matplotlib import ticker  # noqa: E402

METRICS = [("rms_pos_error_last10s_m", "rms position error, last 10 s [m]"),
           ("max_pos_error_after_gust_m", "peak position error after the gust [m]")]


def log_ticks(axis, values):
    """Labelled ticks on a log axis over the data's range. matplotlib's LogLocator labels whole decades only, so a
    study whose errors all lie within one decade (the usual case: 1.2 to 3.5 mm) showed one tick label or none.
    Ticks at 10^k if that gives three, else at 1, 2, 5 x 10^k, else at 1..9 x 10^k, else at four points spread
    evenly (in log) over the range and rounded to the fewest digits that keep them apart and inside; labels are
    plain numbers, minor ticks unlabelled. `axis` is ax.xaxis or ax.yaxis; its limits are set to the data's range
    widened by 5 % of its decades (at least 0.01 decade) on each side."""
    finite = [v for v in values if v is not None and math.isfinite(v) and v > 0]
    if not finite:
        return
    pad = 10.0 ** max(0.01, 0.05 * math.log10(max(finite) / min(finite)))
    lo, hi = min(finite) / pad, max(finite) * pad
    (axis.axes.set_xlim if axis is axis.axes.xaxis else axis.axes.set_ylim)(lo, hi)
    decades = range(math.floor(math.log10(lo)), math.floor(math.log10(hi)) + 1)
    ticks = []
    for subs in ((1,), (1, 2, 5), range(1, 10)):
        ticks = [m * 10.0 ** k for k in decades for m in subs if lo <= m * 10.0 ** k <= hi]
        if len(ticks) >= 3:
            break
    else:
        spread = [lo * (hi / lo) ** ((i + 0.5) / 4) for i in range(4)]
        for digits in range(2, 7):
            ticks = sorted({float(f"{v:.{digits}g}") for v in spread})
            if len(ticks) == 4 and lo <= ticks[0] and ticks[-1] <= hi:
                break
    axis.set_major_locator(ticker.FixedLocator(ticks))
    axis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(ticker.NullFormatter())


def load(out_dir):
    """The study of RESULTS_DIR: (robustness.json, {controller: [csv rows]}, the `*_factor` and `*_drawn` (--draw)
    columns); exits naming
    the file when one is missing or empty."""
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
        factor_columns = [c for c in reader.fieldnames if c.endswith(("_factor", "_drawn"))]
        for row in reader:
            rows.setdefault(row["controller"], []).append(row)
    return study, rows, factor_columns


def value(row, key):
    if row["failed"] == "1":
        return math.inf
    return None if row[key] == "" else float(row[key])  # empty: the metric does not apply (no gust)


def drawn_metrics(rows):
    """A study without a gust has no peak after it: only the metrics some flight has."""
    return [(k, label) for k, label in METRICS
            if any(value(r, k) is not None and math.isfinite(value(r, k)) for rs in rows.values() for r in rs)]


def cdf_figure(rows, metrics, title):
    fig, axes = plt.subplots(1, len(metrics), figsize=(6 * len(metrics), 4.5), squeeze=False)
    axes = axes[0]
    for ax, (key, label) in zip(axes, metrics):
        drawn = []
        for name, rs in rows.items():
            values = sorted(v for v in (value(r, key) for r in rs) if v is not None)
            finite = [v for v in values if math.isfinite(v)]
            if not finite:
                continue
            fraction = [(i + 1) / len(values) for i in range(len(finite))]
            ax.step(finite, fraction, where="post", label=f"{name} ({len(values) - len(finite)} failed)")
            drawn += finite
        ax.set_xlabel(label)
        ax.set_ylabel("fraction of samples")
        ax.set_xscale("log")
        log_ticks(ax.xaxis, drawn)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="lower right")
    fig.suptitle(title)
    return fig


def scatter_figure(rows, metrics, factor_columns, title):
    """Each scaled factor (a row of panels) against each metric (a column, as in the CDF): a study of mass, inertia
    and gust shows which of them the error follows, which one panel of the first factor could not. A row per factor
    keeps the figure as wide as the CDF's however many factors there are (a gust vector scales three)."""
    fig, axes = plt.subplots(len(factor_columns), len(metrics), figsize=(6 * len(metrics), 3.6 * len(factor_columns)),
                             squeeze=False, sharey="col", layout="constrained")  # room for suptitle and labels
    for r, factor in enumerate(factor_columns):
        for c, (key, label) in enumerate(metrics):
            ax = axes[r][c]
            for name, rs in rows.items():
                points = [(float(row[factor]), value(row, key)) for row in rs if value(row, key) is not None]
                ax.scatter([x for x, _ in points], [y for _, y in points], s=14, label=name)
            ax.set_yscale("log")
            ax.set_xlabel(factor)
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
    # After the last set_yscale: a column shares its y axis, and setting the scale resets its ticks.
    for c, (key, _) in enumerate(metrics):
        log_ticks(axes[0][c].yaxis, [value(row, key) for rs in rows.values() for row in rs])
    axes[0][0].legend(loc="best")
    fig.suptitle(title)
    return fig


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    out_dir = argv[1]
    study, rows, factor_columns = load(out_dir)
    metrics = drawn_metrics(rows)
    if not metrics:
        sys.exit(f"plot_robustness.py: {os.path.join(out_dir, 'robustness.csv')} has no completed flight to draw")
    title = f"{study['scenario']}: {study['samples']} samples, seed {study['seed']}"
    save(cdf_figure(rows, metrics, title), out_dir, "robustness_cdf")
    if factor_columns:
        save(scatter_figure(rows, metrics, factor_columns, title), out_dir, "robustness_scatter")
    print(f"figures: {out_dir}/robustness_cdf.png, {out_dir}/robustness_scatter.png (and .pdf)")


if __name__ == "__main__":
    run_guarded(main, sys.argv)
