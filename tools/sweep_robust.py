#!/usr/bin/python3
"""Grid sweep of a controller for nominal performance and robustness, one Markdown table row per combination.

Usage:
  /usr/bin/python3 tools/sweep_robust.py --controller FILE.yaml --grid KEY=V1,V2,... [--grid ...] \
      [--samples 21] [--seed 1] [--helitrack build/bin/helitrack]

For every combination of the --grid values (a vector value is written with ';' between its elements): the nominal
metrics on config/paper_helix.yaml and config/xcell_full_wind.yaml (`helitrack compare`), whether they beat the
cascaded PID (config/controllers/cascaded_pid.yaml, flown in the same sweep) on all six, and the robustness study of
docs/robustness.md on paper_helix (15 % mass, 20 % inertia, 0-2x gust; `helitrack robustness`): the worst rms error
over the last 10 s and the worst peak after the gust over the samples.
"""
import argparse
import itertools
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIOS = ["paper_helix", "xcell_full_wind"]
STUDY = ["--scale", "vehicle.mass_kg=0.85:1.15", "--scale", "vehicle.inertia_diag_kgm2=0.8:1.2",
         "--scale", "wind.gust.velocity_ned_mps=0:2"]
METRICS = ["rms_pos_error_last10s_m", "max_pos_error_after_gust_m", "recovery_time_s"]


def run(cmd):
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode not in (0, 1):
        sys.exit(f"sweep_robust.py: {' '.join(cmd)} failed:\n{result.stdout}{result.stderr}")


def nominal(helitrack, controller, sets, work):
    out = {}
    for scenario in SCENARIOS:
        folder = os.path.join(work, "compare")
        cmd = [helitrack, "compare", os.path.join(ROOT, "config", scenario + ".yaml"), "--controllers", controller,
               "--out", folder]
        for s in sets:
            cmd += ["--set", s]
        run(cmd)
        with open(os.path.join(folder, "comparison.json")) as f:
            metrics = json.load(f)["controllers"][0]["metrics"]
        out[scenario] = [metrics[m] for m in METRICS]
    return out


def robustness(helitrack, controller, sets, samples, seed, work):
    folder = os.path.join(work, "robustness")
    cmd = [helitrack, "robustness", os.path.join(ROOT, "config", "paper_helix.yaml"), "--samples", str(samples),
           "--seed", str(seed), *STUDY, "--controllers", controller, "--out", folder]
    for s in sets:
        cmd += ["--set", s]
    run(cmd)
    with open(os.path.join(folder, "robustness.json")) as f:
        c = json.load(f)["controllers"][0]
    return c["failed"], c["rms_pos_error_last10s_m"]["max"], c["max_pos_error_after_gust_m"]["max"]


def cell(v, fmt):
    return "n/a" if v is None else fmt.format(v)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--controller", required=True)
    parser.add_argument("--grid", action="append", required=True)
    parser.add_argument("--samples", type=int, default=21)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--helitrack", default=os.path.join(ROOT, "build", "bin", "helitrack"))
    args = parser.parse_args()
    grid = []
    for text in args.grid:
        key, _, values = text.partition("=")
        if not key or not values:
            sys.exit(f"sweep_robust.py: --grid expects KEY=V1,V2,..., got '{text}'")
        grid.append((key, [v.replace(";", ",") for v in values.split(",")]))
    with tempfile.TemporaryDirectory() as work:
        pid = nominal(args.helitrack, os.path.join(ROOT, "config", "controllers", "cascaded_pid.yaml"), [], work)
        keys = [k for k, _ in grid]
        print("| " + " | ".join(keys) + " | paper_helix rms / peak / recovery | xcell_full_wind rms / peak / recovery"
              " | beats PID on all six | robustness: failed, worst rms last 10 s, worst peak |")
        print("|" + " --- |" * (len(keys) + 4))
        for values in itertools.product(*[v for _, v in grid]):
            sets = [f"{k}={v}" for k, v in zip(keys, values)]
            m = nominal(args.helitrack, args.controller, sets, work)
            beats = all(a is not None and b is not None and a < b
                        for s in SCENARIOS for a, b in zip(m[s], pid[s]))
            failed, rms, peak = robustness(args.helitrack, args.controller, sets, args.samples, args.seed, work)
            cells = [" / ".join([cell(v[0] * 1e3, "{:.2f} mm"), cell(v[1], "{:.4f}"), cell(v[2], "{:.2f} s")])
                     for v in (m["paper_helix"], m["xcell_full_wind"])]
            print("| " + " | ".join(values) + " | " + " | ".join(cells) + f" | {'yes' if beats else 'no'} | "
                  f"{failed}, {rms * 1e3:.1f} mm, {peak:.3f} m |", flush=True)
        p, x = pid["paper_helix"], pid["xcell_full_wind"]
        print(f"\nPID: paper_helix {p[0] * 1e3:.2f} mm / {p[1]:.4f} / {p[2]:.2f} s, "
              f"xcell_full_wind {x[0] * 1e3:.2f} mm / {x[1]:.4f} / {x[2]:.2f} s")


if __name__ == "__main__":
    main()
