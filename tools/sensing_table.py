#!/usr/bin/python3
"""The closed-loop table of docs/sensing.md: both controllers on perfect, RTK and standard sensing, same seeds.

Usage: /usr/bin/python3 tools/sensing_table.py [BUILD_DIR] [OUT_DIR]
  Flies config/paper_helix{,_rtk,_standard}.yaml and config/xcell_full_wind{,_rtk}.yaml (standard: the RTK file with
  --set sensors.profile=standard) with controllers/mpc_backstepping_tuned.yaml and controllers/cascaded_pid.yaml
  (through --set controller.file=...), into OUT_DIR/<scenario>_<sensing>_<controller>/, and prints a markdown table
  of tracking (against the truth) and estimation metrics from each summary.json.
"""
import json
import os
import subprocess
import sys

build = sys.argv[1] if len(sys.argv) > 1 else "build"
out = sys.argv[2] if len(sys.argv) > 2 else "results/sensing"
cli = os.path.join(build, "bin", "helitrack")
controllers = [("mpc_backstepping_tuned", "controllers/mpc_backstepping_tuned.yaml"),
               ("cascaded_pid", "controllers/cascaded_pid.yaml")]
flights = [
    ("paper_helix", "perfect", "config/paper_helix.yaml", []),
    ("paper_helix", "rtk", "config/paper_helix_rtk.yaml", []),
    ("paper_helix", "standard", "config/paper_helix_standard.yaml", []),
    ("xcell_full_wind", "perfect", "config/xcell_full_wind.yaml", []),
    ("xcell_full_wind", "rtk", "config/xcell_full_wind_rtk.yaml", []),
    ("xcell_full_wind", "standard", "config/xcell_full_wind_rtk.yaml", ["sensors.profile=standard"]),
]
print("| scenario | sensing | controller | RMS error last 10 s [m] | max error after gust [m] | inputs in limits |"
      " est. position RMS N/E/D [mm] | last 10 s [mm] | raw GNSS RMS N/E/D [mm] | est. velocity RMS [mm/s] | est. attitude RMS [mrad] |"
      " GNSS pos./vel. rejected | resets | IMU samples clipped |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for scenario, sensing, path, extra in flights:
    for name, controller in controllers:
        run_dir = os.path.join(out, f"{scenario}_{sensing}_{name}")
        sets = [f"controller.file={controller}"] + extra
        cmd = [cli, "run", path, "--out", run_dir] + sum((["--set", s] for s in sets), [])
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode not in (0, 1):
            sys.exit(f"sensing_table.py: {' '.join(cmd)}: {done.stderr.strip()}")
        summary = json.load(open(os.path.join(run_dir, "summary.json")))
        m = summary["metrics"]
        e = m.get("estimation")
        gust = m["max_pos_error_after_gust_m"]
        row = [scenario, sensing, name, f"{m['rms_pos_error_last10s_m']:.4f}",
               f"{gust:.3f}" if gust is not None else "-", "yes" if m["inputs_within_limits"] else "no"]
        if e:
            row += ["/".join(f"{1e3 * v:.1f}" for v in e["position_rms_ned_m"]),
                    "/".join(f"{1e3 * v:.1f}" for v in e["position_rms_last10s_ned_m"]),
                    "/".join(f"{1e3 * v:.1f}" for v in e["raw_gnss_position_rms_ned_m"]),
                    f"{1e3 * e['velocity_rms_mps']:.1f}", f"{1e3 * e['attitude_rms_rad']:.2f}",
                    f"{e['gnss_position_rejected']}/{e['gnss_velocity_rejected']}", str(e["resets"]),
                    str(e["imu_clipped"])]
        else:
            row += ["-"] * 8
        if m["failed"]:
            row[3] += " (failed)"
        print("| " + " | ".join(row) + " |", flush=True)
