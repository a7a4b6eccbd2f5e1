#!/usr/bin/python3
"""Grid sweep of controller settings with `helitrack run`, one table row per combination.

Usage:
  /usr/bin/python3 tools/sweep_tuned.py SCENARIO.yaml [SCENARIO2.yaml ...] --controller FILE.yaml \
      --grid KEY=V1,V2,... [--grid KEY=...] [--set KEY=VALUE ...] [--jobs 2] [--helitrack build/bin/helitrack]

Every combination of the --grid values (their Cartesian product) is flown on every scenario, with the fixed --set
overrides applied first. KEY is a dotted scenario path (controller.outer.sample_time_s, controller.rate_p, ...); a
vector value is written with ';' between its elements on the command line, e.g. controller.rate_p=[12;12;15]
(commas separate the grid values). Prints a Markdown table: the settings, then per scenario the RMS position error
over the last 10 s, the peak error after the gust onset, the recovery time to 0.1 m, the saturated share, and
whether every input stayed inside its limits. Reads only each run's summary.json (`helitrack run --quiet`).
"""
import argparse
import itertools
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor


def parse_grid(text):
    key, _, values = text.partition("=")
    if not key or not values:
        sys.exit(f"sweep_tuned.py: --grid expects KEY=V1,V2,..., got '{text}'")
    return key, [v.replace(";", ",") for v in values.split(",")]


def fly(helitrack, scenario, controller, overrides, out_dir):
    cmd = [helitrack, "run", scenario, "--quiet", "--out", out_dir]
    for o in overrides:
        cmd += ["--set", o]
    if controller:
        cmd += ["--set", f"controller.file={os.path.relpath(controller, os.path.dirname(scenario))}"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    summary = os.path.join(out_dir, "summary.json")
    if not os.path.isfile(summary):
        return {"error": (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["no summary"]}
    with open(summary) as f:
        return json.load(f)["metrics"]


def fmt(v, digits=4):
    return "n/a" if v is None else f"{v:.{digits}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenarios", nargs="+")
    ap.add_argument("--controller", default="")
    ap.add_argument("--grid", action="append", default=[])
    ap.add_argument("--set", action="append", default=[], dest="fixed")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--helitrack", default="build/bin/helitrack")
    a = ap.parse_args()
    grid = [parse_grid(g) for g in a.grid]
    keys = [k for k, _ in grid]
    combos = list(itertools.product(*[v for _, v in grid])) if grid else [()]
    fixed = [s.replace(";", ",") for s in a.fixed]
    with tempfile.TemporaryDirectory(prefix="sweep_") as tmp:
        jobs = []
        for ci, combo in enumerate(combos):
            overrides = fixed + [f"{k}={v}" for k, v in zip(keys, combo)]
            for si, sc in enumerate(a.scenarios):
                jobs.append((ci, si, sc, overrides, os.path.join(tmp, f"{ci}_{si}")))
        with ThreadPoolExecutor(max_workers=a.jobs) as pool:
            results = list(pool.map(lambda j: fly(a.helitrack, j[2], a.controller, j[3], j[4]), jobs))
    table = {(j[0], j[1]): r for j, r in zip(jobs, results)}
    short = [os.path.splitext(os.path.basename(s))[0] for s in a.scenarios]
    head = [".".join(k.split(".")[-2:]) for k in keys]
    for s in short:
        head += [f"{s} rms10 [m]", f"{s} peak [m]", f"{s} rec [s]", f"{s} sat", f"{s} ok"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for ci, combo in enumerate(combos):
        row = [v for v in combo]
        for si in range(len(a.scenarios)):
            m = table[(ci, si)]
            if "error" in m:
                row += ["fail: " + " ".join(m["error"])[:40], "", "", "", ""]
                continue
            row += [fmt(m["rms_pos_error_last10s_m"]), fmt(m["max_pos_error_after_gust_m"], 3),
                    fmt(m["recovery_time_s"], 2), f"{100 * m['saturated_fraction']:.1f} %",
                    "no" if m["failed"] else ("yes" if m["inputs_within_limits"] else "LIMIT")]
        print("| " + " | ".join(row) + " |", flush=True)


if __name__ == "__main__":
    main()
