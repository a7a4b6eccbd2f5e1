#!/usr/bin/python3
"""Estimate against truth from a helitrack run with sensing on (docs/sensing.md).

Usage: /usr/bin/python3 tools/plot_estimation.py RESULTS_DIR
  (RESULTS_DIR holds timeseries.csv from `helitrack run` of a scenario with an estimator, e.g.
  config/paper_helix_rtk.yaml). Writes into RESULTS_DIR, as PNG and PDF:
  estimation_error: estimate minus truth of position, velocity and attitude per axis with the filter's +-1 sigma
  and +-3 sigma bounds; estimation_innovations: the GNSS position innovations (measurement minus prediction at the
  solution's time of validity). Needs Debian's python3-matplotlib (system interpreter /usr/bin/python3).
  Each error panel is scaled to the steady part of its curves (robust_limit): what rises above that (the gust's
  spike, the first second of the filter's convergence) is clipped at the panel's edge, marked there with orange
  triangles, and the largest value and its time are written above the panel.
"""
import csv
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # pragma: no cover
    sys.exit("plot_estimation.py: matplotlib is missing: run `make deps` and use /usr/bin/python3")

TEXT_COLUMNS = {"status", "estimator_status"}


def load(path):
    columns = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            for key, value in row.items():
                columns.setdefault(key, []).append(value if key in TEXT_COLUMNS else float(value))
    if "x_est_m" not in columns:
        sys.exit(f"plot_estimation.py: {path} has no estimate columns (run a scenario with an estimator)")
    return columns


def wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def quantile(values, q):
    """Linear interpolation between order statistics (helitrack's quantile)."""
    v = sorted(values)
    pos = q * (len(v) - 1)
    i = int(pos)
    return v[i] if i + 1 >= len(v) else v[i] + (pos - i) * (v[i + 1] - v[i])


# The gust at onset makes the sigma of x, y, vx, vy jump tenfold to a hundredfold and the vz error spike, for a
# fraction of a second: scaled to those peaks, as before, the steady error was a flat line. The steady part is the
# 90 % quantile of |value|, so a spike up to a tenth of the flight long does not set the scale (the tests' 3 s flight
# has the gust's 0.1 s); the limit is HEADROOM times that, so the steady part's own excursions stay inside.
STEADY_QUANTILE = 0.9
HEADROOM = 3.0


def robust_limit(curves):
    """Half-height of a panel: HEADROOM x the STEADY_QUANTILE of |value| over all its curves, or None (matplotlib's
    own limits) when nothing exceeds it, so a panel without a spike is drawn as before."""
    magnitudes = [abs(v) for curve in curves for v in curve if math.isfinite(v)]
    if not magnitudes:
        return None
    limit = HEADROOM * quantile(magnitudes, STEADY_QUANTILE)
    return limit if 0.0 < limit < max(magnitudes) else None


def clip_and_mark(ax, t, curves, limit):
    """Sets the panel to +-limit and marks, at its edges, every sample of `curves` beyond it; the largest one is
    written in the panel's right-hand title (its value and time) so the clipped peak is still read off the figure."""
    ax.set_ylim(-limit, limit)
    over = [(abs(v), v, t[i]) for curve in curves for i, v in enumerate(curve) if math.isfinite(v) and abs(v) > limit]
    for edge, marker in ((limit, "^"), (-limit, "v")):
        times = [time for _, v, time in over if (v > 0) == (edge > 0)]
        # Only when there are some: an empty unclipped line still has a bounding box, at the figure's origin,
        # which tight_layout then tries to make room for.
        if times:
            ax.plot(times, [edge] * len(times), marker, color="tab:orange", ms=4, clip_on=False)
    _, peak, when = max(over)
    ax.set_title(f"clipped: peak {peak:.3g} at {when:.2f} s", loc="right", fontsize=7, color="tab:orange")


def aligned(c):
    """The rows after the filter's alignment (their indices) and their times."""
    keep = [i for i, s in enumerate(c["estimator_status"]) if s != "aligning"]
    return keep, [c["t_s"][i] for i in keep]


def error_figure(c):
    """The 3 x 3 panels of estimate minus truth with the +-1 and +-3 sigma bounds, from the columns of load()."""
    keep, t = aligned(c)
    rows = [
        ("position [m]", [("x", "x_est_m", "x_m", "x_sigma_m"), ("y", "y_est_m", "y_m", "y_sigma_m"),
                          ("z", "z_est_m", "z_m", "z_sigma_m")], False),
        ("velocity [m/s]", [("vx", "vx_est_mps", "vx_mps", "vx_sigma_mps"), ("vy", "vy_est_mps", "vy_mps", "vy_sigma_mps"),
                            ("vz", "vz_est_mps", "vz_mps", "vz_sigma_mps")], False),
        ("attitude [rad]", [("phi", "phi_est_rad", "phi_rad", "roll_sigma_rad"),
                            ("theta", "theta_est_rad", "theta_rad", "pitch_sigma_rad"),
                            ("psi", "psi_est_rad", "psi_rad", "yaw_sigma_rad")], True),
    ]
    fig, axes = plt.subplots(3, 3, figsize=(13, 8), sharex=True)
    for r, (label, axes_spec, angular) in enumerate(rows):
        for k, (name, est, truth, sigma) in enumerate(axes_spec):
            ax = axes[r][k]
            err = [c[est][i] - c[truth][i] for i in keep]
            if angular:
                err = [wrap(e) for e in err]
            s = [c[sigma][i] for i in keep]
            ax.plot(t, err, lw=0.8, label="estimate - truth")
            ax.plot(t, s, "k--", lw=0.6, label="+-1 sigma")
            ax.plot(t, [-v for v in s], "k--", lw=0.6)
            ax.plot(t, [3 * v for v in s], "r:", lw=0.6, label="+-3 sigma")
            ax.plot(t, [-3 * v for v in s], "r:", lw=0.6)
            curves = [err, [3 * v for v in s]]
            limit = robust_limit(curves)
            if limit is not None:
                clip_and_mark(ax, t, curves, limit)
            ax.set_title(f"{name} {label}", fontsize=9, loc="left")  # the right is for clip_and_mark's note
            ax.grid(True, lw=0.3)
            if r == 2:
                ax.set_xlabel("t [s]")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    c = load(os.path.join(out, "timeseries.csv"))
    fig = error_figure(c)
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(out, f"estimation_error.{ext}"), dpi=130)
    plt.close(fig)

    keep, t = aligned(c)
    fig, ax = plt.subplots(figsize=(9, 4))
    for name in ("x", "y", "z"):
        ax.plot(t, [c[f"gnss_innov_{name}_m"][i] for i in keep], lw=0.8, label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("GNSS position innovation [m]")
    ax.grid(True, lw=0.3)
    ax.legend()
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(out, f"estimation_innovations.{ext}"), dpi=130)
    plt.close(fig)
    print(f"plot_estimation.py: {out}/estimation_error.png, {out}/estimation_innovations.png")


if __name__ == "__main__":
    main()
