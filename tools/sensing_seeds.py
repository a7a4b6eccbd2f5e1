#!/usr/bin/python3
"""The sensing study over seeds of docs/sensing.md ("Over seeds"): every case flown for N sensor seeds, median and p90.

Usage: /usr/bin/python3 tools/sensing_seeds.py [BUILD_DIR] [OUT_DIR] [--seeds N] [--jobs J] [--reuse]
  Flies config/paper_helix_rtk.yaml and config/xcell_full_wind_rtk.yaml with controllers/mpc_backstepping_tuned.yaml
  for sensors.seed = 1..N (default 20) in each case below (the world changed through sensors.*, the filter left on
  its datasheet assumptions), into OUT_DIR/<scenario>/<case>/seed_<k>/, and prints one markdown table per scenario
  with the median and p90 over the seeds of each figure, read from each run's summary.json (metrics.estimation).
  Every case is a list of --set overrides; the world differs from what the filter assumes only where it says so.
"""
import csv
import json
import os
import statistics
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

args = [a for a in sys.argv[1:]]
seeds, jobs = 20, 2
reuse = "--reuse" in args  # read the runs already in OUT_DIR instead of flying them again
if reuse:
    args.remove("--reuse")
for flag in ("--seeds", "--jobs"):
    if flag in args:
        i = args.index(flag)
        value = int(args[i + 1])
        del args[i:i + 2]
        if flag == "--seeds":
            seeds = value
        else:
            jobs = value
build = args[0] if len(args) > 0 else "build"
out = args[1] if len(args) > 1 else "results/sensing_seeds"
cli = os.path.join(build, "bin", "helitrack")

# The rtk profile's datasheet figures (docs/sensing.md, "Profiles"), which the filter keeps assuming.
GNSS_POSITION_SIGMA = [0.008493, 0.008493, 0.014826]
GNSS_VELOCITY_SIGMA = 0.042467
GYRO_WALK, ACCEL_WALK = 4e-5, 4e-4
HARD_IRON_T = 5e-6
OUTAGE_START_S, OUTAGE_S, LIMIT_S = 12.0, 10.0, 3.0


def vec(v):
    return "[" + ", ".join(f"{x:.6g}" for x in v) + "]"


gnss_x3 = [f"sensors.gnss.position_sigma_m={vec([3 * s for s in GNSS_POSITION_SIGMA])}",
           f"sensors.gnss.velocity_sigma_mps={vec([3 * GNSS_VELOCITY_SIGMA] * 3)}",
           "sensors.gnss.correlation_time_s=1.0"]
walks_x10 = [f"sensors.imu.gyro_bias_random_walk_radps_rts={10 * GYRO_WALK:g}",
             f"sensors.imu.accel_bias_random_walk_mps2_rts={10 * ACCEL_WALK:g}"]


def hard_iron(axis):
    v = [0.0, 0.0, 0.0]
    v[axis] = HARD_IRON_T
    return [f"sensors.heading.hard_iron_body_t={vec(v)}"]


estimate_hard_iron = [f"estimator.hard_iron_sigma_t={HARD_IRON_T:g}"]
late_stamp = ["sensors.gnss.time_stamp_error_s=0.05"]
early_stamp = ["sensors.gnss.time_stamp_error_s=-0.05"]
outage = [f"sensors.gnss.outage_start_s={OUTAGE_START_S}", f"sensors.gnss.outage_duration_s={OUTAGE_S}",
          f"estimator.dead_reckoning_limit_s={LIMIT_S}"]

CASES = [
    ("matched", "(a) matched", []),
    ("gnss_x3_T1s", "(b) GNSS noise x3, T = 1 s", gnss_x3),
    ("bias_walk_x10", "(b) bias walks x10", walks_x10),
    ("hard_iron_x", "(b) hard iron 5 uT body x, taken as calibrated", hard_iron(0)),
    ("hard_iron_y", "(b) hard iron 5 uT body y, taken as calibrated", hard_iron(1)),
    ("hard_iron_z", "(b) hard iron 5 uT body z, taken as calibrated", hard_iron(2)),
    ("hard_iron_x_est", "(b) hard iron 5 uT body x, estimated (5 uT prior)", hard_iron(0) + estimate_hard_iron),
    ("hard_iron_y_est", "(b) hard iron 5 uT body y, estimated", hard_iron(1) + estimate_hard_iron),
    ("hard_iron_z_est", "(b) hard iron 5 uT body z, estimated", hard_iron(2) + estimate_hard_iron),
    ("latency_late", "(b) GNSS stamp 0.05 s late (latency taken as 0.06 s)", late_stamp),
    ("latency_early", "(b) GNSS stamp 0.05 s early (latency taken as 0.16 s)", early_stamp),
    ("all_mismatched", "(b) all at once (GNSS x3 T 1 s, walks x10, hard iron x estimated, stamp late)",
     gnss_x3 + walks_x10 + hard_iron(0) + estimate_hard_iron + late_stamp),
    ("outage", "(c) 10 s GNSS outage from 12 s over the gust, limit 3 s", outage),
]
SCENARIOS = [("paper_helix_rtk", "config/paper_helix_rtk.yaml"),
             ("xcell_full_wind_rtk", "config/xcell_full_wind_rtk.yaml")]
CONTROLLER = "controllers/mpc_backstepping_tuned.yaml"


def fly(scenario, path, case, sets, seed):
    run_dir = os.path.join(out, scenario, case, f"seed_{seed}")
    all_sets = [f"controller.file={CONTROLLER}", f"sensors.seed={seed}"] + sets
    cmd = [cli, "run", path, "--out", run_dir, "--quiet"] + sum((["--set", s] for s in all_sets), [])
    if not (reuse and os.path.exists(os.path.join(run_dir, "summary.json"))):
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode not in (0, 1):
            sys.exit(f"sensing_seeds.py: {' '.join(cmd)}: {done.stderr.strip()}")
    with open(os.path.join(run_dir, "summary.json")) as f:
        summary = json.load(f)
    return summary, run_dir


# The reported covariance is the filter's at its fusion horizon, 0.115 s behind the output (docs/sensing.md,
# "Limitations"): for that long after the gust's velocity step the output's error runs ahead of it. The window left
# out of the second bound figure: the horizon and one GNSS period after the onset.
GUST_WINDOW_S = 0.25
BOUND_999 = 3.2905  # two-sided 99.9 % of a Gaussian, per axis


# The window of the outage's recovery (GNSS back at 22 s, fused at the filter's horizon: 22.115 s) over which every
# case's largest tilt step is measured too: what the same flight does there without an outage.
STEP_WINDOW_S = (OUTAGE_START_S + OUTAGE_S + 0.115 - 1e-9, OUTAGE_START_S + OUTAGE_S + 0.115 + 1.0 + 1e-9)


def csv_figures(run_dir, gust_onset_s):
    """From timeseries.csv: the max |e_i| / sigma_i outside the gust's window, the share of (sample, axis) pairs
    beyond the 99.9 % bound, over the samples after the alignment, and the largest change of a rotor tilt command
    (a, b) from one controller sample to the next in STEP_WINDOW_S."""
    worst, beyond, count, step = 0.0, 0, 0, 0.0
    previous = None
    with open(os.path.join(run_dir, "timeseries.csv")) as f:
        for r in csv.DictReader(f):
            t = float(r["t_s"])
            tilt = (float(r["a_rad"]), float(r["b_rad"]))
            if previous is not None and STEP_WINDOW_S[0] <= t <= STEP_WINDOW_S[1]:
                step = max(step, abs(tilt[0] - previous[0]), abs(tilt[1] - previous[1]))
            previous = tilt
            if r["estimator_status"] == "aligning":
                continue
            for a in "xyz":
                z = abs(float(r[a + "_est_m"]) - float(r[a + "_m"])) / float(r[a + "_sigma_m"])
                beyond += z > BOUND_999
                count += 1
                if not (gust_onset_s is not None and gust_onset_s <= t < gust_onset_s + GUST_WINDOW_S):
                    worst = max(worst, z)
    return worst, 100.0 * beyond / count, step


def quantile(values, q):
    """The q-quantile by linear interpolation between order statistics (numpy's default)."""
    v = sorted(values)
    h = (len(v) - 1) * q
    lo = int(h)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (h - lo) * (v[hi] - v[lo])


def figures(flown, sets):
    summary, run_dir = flown
    m = summary["metrics"]
    e = m["estimation"]
    gust = summary["scenario"]["wind"]["gust"]
    norm_outside_gust, beyond, step = csv_figures(run_dir, gust["onset_s"] if gust["enabled"] else None)
    fixes = e["gnss_position_fused"] + e["gnss_position_rejected"]
    f = {
        "track": m["rms_pos_error_last10s_m"] * 1e3,
        "est_max": e["position_error_max_m"] * 1e3,
        "norm_max": e["position_normalised_error_max"],
        "norm_outside_gust": norm_outside_gust,
        "beyond": beyond,
        "window_step": step,
        "rejected": 100.0 * e["gnss_position_rejected"] / fixes if fixes else 0.0,
        "resets": e["resets"],
        "heading": e["heading_rms_from_20s_rad"] * 1e3,
        "failed": m["failed"],
    }
    outage_case = any(s.startswith("sensors.gnss.outage_start_s=") for s in sets)
    if outage_case and e["failsafe_first_s"] is not None:
        f["engage"] = e["failsafe_first_s"] - (OUTAGE_START_S + LIMIT_S)
    if outage_case and e["dead_reckoning_first_s"] is not None:
        f["dr"] = e["dead_reckoning_first_s"] - OUTAGE_START_S
        f["dr_norm"] = e["dead_reckoning_normalised_error_max"]
    f["deviation"] = e["failsafe_max_deviation_m"]
    if e["gnss_recovery_s"] is not None:
        f["tilt_step"] = e["gnss_recovery_tilt_step_max_rad"]
        f["thrust_step"] = e["gnss_recovery_thrust_step_max_n"]
    return f


def cell(rows, key, fmt):
    values = [r[key] for r in rows if key in r]
    if len(values) < len(rows):
        return "-"
    return f"{fmt.format(statistics.median(values))} / {fmt.format(quantile(values, 0.9))}"


COLUMNS = [("tracking RMS last 10 s [mm]", "track", "{:.1f}"),
           ("max est. position error [mm]", "est_max", "{:.1f}"),
           ("max error / sigma", "norm_max", "{:.2f}"),
           ("the same outside 0.25 s after the gust", "norm_outside_gust", "{:.2f}"),
           ("beyond 3.29 sigma [%]", "beyond", "{:.3f}"),
           ("GNSS rejected [%]", "rejected", "{:.2f}"),
           ("resets", "resets", "{:.0f}"),
           ("heading RMS from 20 s [mrad]", "heading", "{:.2f}"),
           ("outage: dead reckoning from its start [s]", "dr", "{:.2f}"),
           ("outage: max error / sigma dead reckoning", "dr_norm", "{:.2f}"),
           ("outage: failsafe engaged minus (start + limit) [s]", "engage", "{:.3f}"),
           ("max deviation in failsafe [m]", "deviation", "{:.3f}"),
           ("largest tilt step within 1 s of recovery [rad]", "tilt_step", "{:.4f}"),
           ("largest tilt step 22.115-23.115 s [rad]", "window_step", "{:.4f}")]

with ThreadPoolExecutor(max_workers=jobs) as pool:
    for scenario, path in SCENARIOS:
        print(f"\n{scenario}, {CONTROLLER}, sensors.seed 1..{seeds}: median / p90 over the seeds\n")
        print("| case | " + " | ".join(c[0] for c in COLUMNS) + " | failed |")
        print("|---" * (len(COLUMNS) + 2) + "|")
        for case, label, sets in CASES:
            runs = list(pool.map(lambda k: figures(fly(scenario, path, case, sets, k), sets), range(1, seeds + 1)))
            row = [label] + [cell(runs, key, fmt) for _, key, fmt in COLUMNS]
            row.append(str(sum(r["failed"] for r in runs)))
            print("| " + " | ".join(row) + " |", flush=True)
