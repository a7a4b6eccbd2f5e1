#!/usr/bin/env python3
"""The identification figures of docs/identification.md: for each case (rtk sensors; standard sensors; rtk with the
excitation halved) and each sensor seed, `helitrack run config/identify/hover_chirps_rtk.yaml --sensor-log` flies
the unknown helicopter, `helitrack identify` identifies it from the X-Cell file and validates it on the doublet
flight; printed as Markdown: per parameter the seeds in which it was identified (the others held it at the X-Cell
prior, as the guidelines say), the median and p90 of |error| over those seeds, the share of them whose 95 % bound
holds the truth, and the median (p90) Theil coefficients of the validation.

Usage: /usr/bin/python3 tools/identify_study.py BUILD_DIR OUT_DIR [SEEDS]   (SEEDS: 20 unless given)
"""
import json
import pathlib
import subprocess
import sys

import yaml

ROOT = pathlib.Path(__file__).resolve().parent.parent
TRUTH_DELAY_S = 0.015  # hover_chirps_rtk.yaml's plant.actuator_delay_s


def truth():
    v = yaml.safe_load((ROOT / "config/identify/unknown_vehicle.yaml").read_text())
    t = {"mass_kg": v["mass_kg"], "hub_stiffness_nm_per_rad": v["hub_stiffness_nm_per_rad"],
         "rotor_torque_coeff_m_per_sqrt_n": v["rotor_torque_coeff_m_per_sqrt_n"],
         "plant.actuator_delay_s": TRUTH_DELAY_S}
    for i in range(3):
        t[f"inertia_diag_kgm2[{i}]"] = v["inertia_diag_kgm2"][i]
    return t


def halved_excitation():
    doc = yaml.safe_load((ROOT / "config/identify/hover_chirps_rtk.yaml").read_text())
    items = []
    for e in doc["excitation"]:
        e = dict(e, magnitude=e["magnitude"] / 2)
        items.append("{" + ", ".join(f"{k}: {v}" for k, v in e.items()) + "}")
    return "excitation=[" + ", ".join(items) + "]"


CASES = [("rtk", []), ("standard", ["--set", "sensors.profile=standard"]),
         ("rtk, excitation halved", ["--set", halved_excitation()])]


def percentile(values, q):
    s = sorted(values)
    return s[min(len(s) - 1, int(round(q * (len(s) - 1))))]


def main():
    build, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    seeds = int(sys.argv[3]) if len(sys.argv) > 3 else 20
    helitrack = str(build / "bin" / "helitrack")
    exact = truth()
    validation = out / "validation"
    subprocess.run([helitrack, "run", str(ROOT / "config/identify/hover_doublets_rtk.yaml"), "--sensor-log", "--quiet",
                    "--out", str(validation)], check=True)
    print("| case | parameter | truth | identified in | median abs error | p90 abs error | truth inside 95 % bound |")
    print("|---|---|---|---|---|---|---|")
    theil_rows = []
    for name, extra in CASES:
        errors, inside, theil = {}, {}, {}
        for seed in range(1, seeds + 1):
            folder = out / f"{name.split(',')[0]}{'_half' if 'halved' in name else ''}_{seed}"
            subprocess.run([helitrack, "run", str(ROOT / "config/identify/hover_chirps_rtk.yaml"), "--sensor-log",
                            "--quiet", "--set", f"sensors.seed={seed}", *extra, "--out", str(folder / "flight")],
                           check=True)
            subprocess.run([helitrack, "identify", str(folder / "flight/sensor_log"), "--vehicle",
                            str(ROOT / "config/vehicles/xcell60.yaml"), "--validate", str(validation / "sensor_log"),
                            "--quiet", "--out", str(folder / "identify")], check=True)
            doc = json.loads((folder / "identify/identify.json").read_text())
            for p in doc["parameters"]:
                errors.setdefault(p["key"], [])
                inside.setdefault(p["key"], [])
                if not p["identified"]:
                    continue
                errors[p["key"]].append(100 * abs(p["estimate"] - exact[p["key"]]) / abs(exact[p["key"]]))
                inside[p["key"]].append(abs(p["estimate"] - exact[p["key"]]) <= 1.96 * p["sigma"])
            for o in doc["validation"][0]["outputs"]:
                theil.setdefault(o["output"], []).append(o["theil"])
        for key, e in errors.items():
            if not e:
                print(f"| {name} | {key} | {exact[key]:.5g} | 0 of {seeds} | - | - | - |")
                continue
            print(f"| {name} | {key} | {exact[key]:.5g} | {len(e)} of {seeds} | {percentile(e, 0.5):.2f} % | "
                  f"{percentile(e, 0.9):.2f} % | {sum(inside[key])} of {len(inside[key])} |")
        theil_rows.append((name, {k: percentile(v, 0.5) for k, v in theil.items()},
                           {k: percentile(v, 0.9) for k, v in theil.items()}))
    outputs = list(theil_rows[0][1].keys())
    print()
    print("| case | " + " | ".join(outputs) + " |")
    print("|---|" + "---|" * len(outputs))
    for name, median, p90 in theil_rows:
        print(f"| {name} | " + " | ".join(f"{median.get(k, float('nan')):.3f} ({p90.get(k, float('nan')):.3f})"
                                          for k in outputs) + " |")


if __name__ == "__main__":
    main()
