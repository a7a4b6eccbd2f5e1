#!/usr/bin/env python3
"""The margins table of docs/margins.md: `helitrack analyze --bisect` for every shipped controller on both force
models at hover, printed as a Markdown table (measured margins of each actuator loop break; the nonlinear flight's
boundaries beside them).

Usage: /usr/bin/python3 tools/margins_table.py BUILD_DIR OUT_DIR
"""
import json
import pathlib
import subprocess
import sys

CONTROLLERS = ["mpc_backstepping_paper", "mpc_backstepping_tuned", "mpc_backstepping_robust",
               "mpc_backstepping_constrained", "cascaded_pid"]
FIDELITIES = ["paper", "full"]
LOOPS = ["actuator.thrust_main_n", "actuator.thrust_tail_n", "actuator.tilt_lon_rad", "actuator.tilt_lat_rad"]


def fmt(value, spec):
    return "none" if value is None else format(value, spec)


def main():
    build, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    root = pathlib.Path(__file__).resolve().parent.parent
    rows = []
    for controller in CONTROLLERS:
        for fidelity in FIDELITIES:
            folder = out / f"{controller}_{fidelity}"
            subprocess.run([str(build / "bin" / "helitrack"), "analyze", str(root / "config/analysis/hover_paper.yaml"),
                            "--set", f"controller.file=../controllers/{controller}.yaml", "--set",
                            f"plant.fidelity={fidelity}", "--bisect", "--quiet", "--out", str(folder)], check=True)
            doc = json.loads((folder / "analysis.json").read_text())
            bounds = doc["nonlinear_boundaries"]
            for loop in doc["loops"]:
                m = loop["margins"] or {}
                gains = bounds["effectiveness_at_instability"].get(loop["break"], {})
                rows.append([controller, fidelity, loop["break"].split(".")[1],
                             fmt(m.get("gain_margin_up_db"), ".1f"), fmt(gains.get("gain_margin_up_db"), ".1f"),
                             fmt(m.get("gain_margin_down_db"), ".1f"), fmt(gains.get("gain_margin_down_db"), ".1f"),
                             fmt(m.get("phase_margin_deg"), ".1f"), fmt(m.get("crossover_hz"), ".2f"),
                             fmt(m.get("delay_margin_s"), ".4f"), fmt(gains.get("delay_at_instability_s"), ".3f"),
                             fmt(bounds["delay_at_instability_s"], ".3f"),
                             fmt(m.get("disk_margin_alpha"), ".2f"), fmt(m.get("disk_phase_deg"), ".0f")])
    header = ["controller", "force model", "loop", "GM up dB", "(nonlinear)", "GM down dB", "(nonlinear)",
              "PM deg", "at Hz", "DM s", "(nonlinear, this channel)", "(nonlinear, all channels)", "disk alpha",
              "disk +-deg"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
