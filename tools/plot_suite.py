#!/usr/bin/python3
"""Figures of a `helitrack suite` run.

Usage: /usr/bin/python3 tools/plot_suite.py SUITE_DIR
  (SUITE_DIR holds suite.json). Writes, as PNG and PDF into SUITE_DIR:
  suite_tracking: the RMS and maximum position error per scenario, one bar per controller (log scale);
  suite_cost: what the tracking costs per scenario: rotor-tilt travel |da| + |db| per second and the share of
  samples with a or b on its limit.
Needs Debian's python3-matplotlib.
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_run import plt, save  # noqa: E402


def metric(flight, *path):
    value = flight["metrics"]
    for key in path:
        value = value.get(key) if isinstance(value, dict) else None
    return value


def grouped_bars(ax, scenarios, controllers, values, ylabel, log=False):
    width = 0.8 / max(1, len(controllers))
    for k, controller in enumerate(controllers):
        xs = [i + (k - (len(controllers) - 1) / 2) * width for i in range(len(scenarios))]
        ys = [values.get((s, controller)) for s in scenarios]
        ax.bar([x for x, y in zip(xs, ys) if y is not None], [y for y in ys if y is not None], width,
               label=controller)
    ax.set_xticks(range(len(scenarios)))
    ax.set_xticklabels(scenarios, rotation=30, ha="right")
    ax.set_ylabel(ylabel)
    if log:
        ax.set_yscale("log")
    ax.grid(True, axis="y", alpha=0.3)


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    out_dir = argv[1]
    path = os.path.join(out_dir, "suite.json")
    if not os.path.isfile(path):
        sys.exit(f"plot_suite.py: missing {path} (run `helitrack suite DIR --controllers ... --out {out_dir}` first)")
    with open(path) as f:
        suite = json.load(f)
    flights = suite["flights"]
    if not flights:
        sys.exit(f"plot_suite.py: {path} has no flights")
    scenarios = list(dict.fromkeys(f["scenario"] for f in flights))
    controllers = list(dict.fromkeys(f["controller"] for f in flights))

    def table(*keys, scale=1.0, floor=None):
        out = {}
        for f in flights:
            v = metric(f, *keys)
            if v is not None:
                out[(f["scenario"], f["controller"])] = max(scale * v, floor) if floor else scale * v
        return out

    fig, axes = plt.subplots(2, 1, figsize=(11, 8), sharex=True)
    grouped_bars(axes[0], scenarios, controllers, table("rms_pos_error_m", floor=1e-4), "RMS |P - P_ref| [m]", True)
    grouped_bars(axes[1], scenarios, controllers, table("max_pos_error_m", floor=1e-4), "max |P - P_ref| [m]", True)
    axes[0].legend(loc="best")
    fig.suptitle("Scenario suite: tracking error")
    fig.tight_layout()
    save(fig, out_dir, "suite_tracking")

    travel = {}
    on_limit = {}
    for f in flights:
        key = (f["scenario"], f["controller"])
        a = metric(f, "input_cost", "a", "travel_rad_per_s")
        b = metric(f, "input_cost", "b", "travel_rad_per_s")
        if a is not None and b is not None:
            travel[key] = a + b
        la = metric(f, "input_cost", "a", "on_limit_fraction")
        lb = metric(f, "input_cost", "b", "on_limit_fraction")
        if la is not None and lb is not None:
            on_limit[key] = 100.0 * max(la, lb)
    fig, axes = plt.subplots(2, 1, figsize=(11, 8), sharex=True)
    grouped_bars(axes[0], scenarios, controllers, travel, "rotor-tilt travel |da|+|db| [rad/s]")
    grouped_bars(axes[1], scenarios, controllers, on_limit, "a or b on its limit [% of samples]")
    axes[0].legend(loc="best")
    fig.suptitle("Scenario suite: what the tracking costs")
    fig.tight_layout()
    save(fig, out_dir, "suite_cost")


if __name__ == "__main__":
    main(sys.argv)
