#!/usr/bin/python3
"""Draws the paper's figures 2-6 from a helitrack run.

Usage: /usr/bin/python3 tools/plot_run.py RESULTS_DIR
  (RESULTS_DIR holds timeseries.csv and summary.json from `helitrack run`). Writes fig2_trajectory_3d,
  fig3_position, fig4_attitude, fig5_attitude_error and fig6_inputs as PNG and PDF into RESULTS_DIR.
Needs matplotlib: Debian's python3-matplotlib, installed for the system interpreter /usr/bin/python3
(`make deps` installs it).
"""
import csv
import json
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # pragma: no cover - message for a machine without the package
    sys.exit("plot_run.py: matplotlib is missing: run `make deps` and use /usr/bin/python3")


def load_timeseries(path):
    """Columns of a timeseries.csv as lists (floats, except `status`); exits naming the file and line if malformed."""
    columns = {}
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        for line, row in enumerate(reader, start=2):
            if None in row or None in row.values():
                sys.exit(f"{os.path.basename(sys.argv[0])}: {path} line {line}: wrong number of columns")
            for key, value in row.items():
                if key == "status":
                    columns.setdefault(key, []).append(value)
                    continue
                try:
                    columns.setdefault(key, []).append(float(value))
                except ValueError:
                    sys.exit(f"{os.path.basename(sys.argv[0])}: {path} line {line}, column {key}: "
                             f"not a number: {value!r}")
    if not columns:
        sys.exit(f"{os.path.basename(sys.argv[0])}: {path} has no samples")
    return columns


def run_guarded(main, argv):
    """Runs a tool's main: a malformed results folder (bad JSON, a missing key or column, an unreadable file) ends
    with one line naming the problem and exit status 1, not a traceback."""
    tool = os.path.basename(argv[0])
    try:
        main(argv)
    except json.JSONDecodeError as e:
        sys.exit(f"{tool}: malformed JSON in {argv[1] if len(argv) > 1 else '?'}: {e}")
    except KeyError as e:
        sys.exit(f"{tool}: malformed results in {argv[1] if len(argv) > 1 else '?'}: missing key or column {e}")
    except (OSError, ValueError, TypeError, IndexError) as e:
        sys.exit(f"{tool}: malformed results in {argv[1] if len(argv) > 1 else '?'}: {e}")


def wrap(angle):
    return math.remainder(angle, 2.0 * math.pi)


def mark_gust(ax, onset):
    if onset is not None:
        ax.axvline(onset, color="tab:red", linestyle=":", linewidth=1.0, label="gust onset")


def tight_artists(fig):
    """What the tight crop of `save` must keep: the figure's own list, plus the axis labels of every 3D axes.
    matplotlib's Axes3D.get_tightbbox leaves its axis labels out (matplotlib issues 28117 and 31568, still so in
    Debian's 3.6), so bbox_inches="tight" alone cut the z label of fig2 off at the right edge."""
    labels = [axis.label for ax in fig.axes if hasattr(ax, "zaxis") for axis in (ax.xaxis, ax.yaxis, ax.zaxis)]
    return fig.get_default_bbox_extra_artists() + labels


def save(fig, out_dir, name):
    for ext in ("png", "pdf"):
        final = os.path.join(out_dir, f"{name}.{ext}")
        tmp = os.path.join(out_dir, f".{name}.tmp.{ext}")
        fig.savefig(tmp, dpi=130, bbox_inches="tight", bbox_extra_artists=tight_artists(fig), format=ext)
        os.replace(tmp, final)  # whole or not at all
    plt.close(fig)


def trajectory_3d_figure(d, onset, title):
    """Fig. 2: the 3D trajectory (altitude = -z in NED), flight against reference, the gust onset marked."""
    t = d["t_s"]
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    ax.plot(d["x_ref_m"], d["y_ref_m"], [-z for z in d["z_ref_m"]], "k--", linewidth=1.0, label="reference")
    ax.plot(d["x_m"], d["y_m"], [-z for z in d["z_m"]], "tab:blue", linewidth=1.2, label="flight")
    if onset is not None:
        k = min(range(len(t)), key=lambda i: abs(t[i] - onset))
        ax.scatter([d["x_m"][k]], [d["y_m"][k]], [-d["z_m"][k]], color="tab:red", label="gust onset")
    ax.set_xlabel("x (north) [m]")
    ax.set_ylabel("y (east) [m]")
    ax.set_zlabel("altitude -z [m]")
    ax.set_title(f"{title}: 3D position trajectory")
    ax.legend()
    return fig


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    out_dir = argv[1]
    ts_path = os.path.join(out_dir, "timeseries.csv")
    summary_path = os.path.join(out_dir, "summary.json")
    for p in (ts_path, summary_path):
        if not os.path.isfile(p):
            sys.exit(f"plot_run.py: missing {p} (run `helitrack run SCENARIO --out {out_dir}` first)")
    d = load_timeseries(ts_path)
    with open(summary_path) as f:
        summary = json.load(f)
    scenario = summary.get("scenario", {})
    gust = scenario.get("wind", {}).get("gust", {})
    onset = gust.get("onset_s") if gust.get("enabled", False) else None
    limits = scenario.get("vehicle", {}).get("limits", {})
    title = scenario.get("name", os.path.basename(os.path.normpath(out_dir)))
    t = d["t_s"]

    save(trajectory_3d_figure(d, onset, title), out_dir, "fig2_trajectory_3d")

    # Fig. 3: position and its error.
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for i, axis in enumerate("xyz"):
        ax = axes[i][0]
        ax.plot(t, d[f"{axis}_ref_m"], "k--", linewidth=1.0, label="reference")
        ax.plot(t, d[f"{axis}_m"], "tab:blue", linewidth=1.2, label="flight")
        mark_gust(ax, onset)
        ax.set_ylabel(f"{axis} [m]")
        ax = axes[i][1]
        ax.plot(t, [a - b for a, b in zip(d[f"{axis}_m"], d[f"{axis}_ref_m"])], "tab:blue", linewidth=1.2)
        mark_gust(ax, onset)
        ax.set_ylabel(f"{axis} - {axis}_ref [m]")
        ax.grid(True, alpha=0.3)
        axes[i][0].grid(True, alpha=0.3)
    axes[0][0].legend(loc="best")
    axes[0][0].set_title("position (NED)")
    axes[0][1].set_title("position error")
    for ax in axes[2]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"{title}: position and tracking error")
    save(fig, out_dir, "fig3_position")

    # Fig. 4: attitude against the desired attitude.
    names = [("phi", "roll"), ("theta", "pitch"), ("psi", "yaw")]
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for ax, (n, label) in zip(axes, names):
        ax.plot(t, d[f"{n}_d_rad"], "k--", linewidth=1.0, label="desired")
        ax.plot(t, d[f"{n}_rad"], "tab:blue", linewidth=1.2, label="flight")
        mark_gust(ax, onset)
        ax.set_ylabel(f"{label} {n} [rad]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{title}: attitude")
    save(fig, out_dir, "fig4_attitude")

    # Fig. 5: attitude error (yaw wrapped to (-pi, pi]).
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for ax, (n, label) in zip(axes, names):
        err = [wrap(a - b) for a, b in zip(d[f"{n}_rad"], d[f"{n}_d_rad"])]
        ax.plot(t, err, "tab:blue", linewidth=1.2)
        mark_gust(ax, onset)
        ax.set_ylabel(f"{n} - {n}_d [rad]")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{title}: attitude error between actual and desired")
    save(fig, out_dir, "fig5_attitude_error")

    # Fig. 6: control inputs with their limits.
    inputs = [("T_M_N", "T_M [N]", [limits.get("thrust_main_max_n")]),
              ("T_T_N", "T_T [N]", [limits.get("thrust_tail_max_n"), -limits.get("thrust_tail_max_n", 0) or None]),
              ("a_rad", "a [rad]", [limits.get("tilt_max_rad"), -limits.get("tilt_max_rad", 0) or None]),
              ("b_rad", "b [rad]", [limits.get("tilt_max_rad"), -limits.get("tilt_max_rad", 0) or None])]
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for ax, (key, label, bounds) in zip(axes, inputs):
        ax.plot(t, d[key], "tab:blue", linewidth=1.0)
        lo, hi = min(d[key]), max(d[key])
        span = max(hi - lo, 1e-6)
        for b in bounds:
            # Draw a limit only when it is near the signal, so the signal stays readable.
            if b is not None and lo - 2 * span <= b <= hi + 2 * span:
                ax.axhline(b, color="tab:gray", linestyle="--", linewidth=0.8, label="limit")
        mark_gust(ax, onset)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{title}: control inputs")
    save(fig, out_dir, "fig6_inputs")
    print(f"figures: {out_dir}/fig2_trajectory_3d.png .. fig6_inputs.png (and .pdf)")


if __name__ == "__main__":
    run_guarded(main, sys.argv)
