#!/usr/bin/env python3
"""The margins tables of docs/margins.md: `helitrack analyze --bisect` for every shipped controller on both force
models at hover, printed as two Markdown tables: the measured margins of each actuator loop break with the nonlinear
flight's boundaries beside them; the linear model's margins with its agreement with the measurement; its
closed-loop poles; the multiloop disk margin of the actuator vector with the nonlinear flights at its gain range's
ends.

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
    rows, linear_rows, pole_rows, vector_rows = [], [], [], []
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
                linear = loop.get("linear") or {}
                k = linear.get("margins") or {}
                agree = linear.get("against_measurement") or {}
                linear_rows.append([controller, fidelity, loop["break"].split(".")[1],
                                    fmt(k.get("gain_margin_up_db"), ".1f"), fmt(k.get("gain_margin_down_db"), ".1f"),
                                    fmt(k.get("phase_margin_deg"), ".1f"), fmt(k.get("crossover_hz"), ".2f"),
                                    fmt(k.get("delay_margin_s"), ".4f"), fmt(k.get("disk_margin_alpha"), ".2f"),
                                    fmt(k.get("peak_sensitivity"), ".2f"), fmt(agree.get("max_db"), ".2f"),
                                    fmt(agree.get("max_deg"), ".1f"), str(agree.get("points", 0))])
            vector = doc["linear_model"].get("actuator_vector") or {}
            edges = bounds.get("actuator_vector_disk_edges") or {}
            own = vector.get("loop_at_a_time_disk_alpha") or []
            gain_db = vector.get("disk_gain_db") or [None, None]

            def edge(name):
                e = edges.get(name)
                return "n/a" if e is None else ("stable" if e["stable"] else "UNSTABLE")

            vector_rows.append([controller, fidelity, fmt(vector.get("disk_alpha"), ".3f"),
                                f'{fmt(gain_db[0], ".1f")} / {fmt(gain_db[1], ".1f")}',
                                fmt(vector.get("disk_phase_deg"), ".1f"), fmt(vector.get("disk_frequency_hz"), ".2f"),
                                fmt(vector.get("coupled_disk_alpha"), ".3f"),
                                fmt(min(own) if own else None, ".3f"), edge("gain_low"),
                                edge("gain_low_main_rotor_nominal"), edge("gain_high")])
            poles = doc["linear_model"].get("poles") or []
            oscillatory = [p for p in poles if p["s"] is not None and p["s"][1] > 0.0]
            least = min(oscillatory, key=lambda p: p["damping"]) if oscillatory else None
            slowest = max((p for p in poles if p["s"] is not None), key=lambda p: p["s"][0], default=None)
            pole_rows.append([controller, fidelity, str(len(poles)),
                              "none" if least is None else f'{least["damping"]:.2f} at {least["frequency_hz"]:.2f} Hz',
                              "none" if slowest is None else f'{slowest["s"][0]:.3f}'])
    header = ["controller", "force model", "loop", "GM up dB", "(nonlinear)", "GM down dB", "(nonlinear)",
              "PM deg", "at Hz", "DM s", "(nonlinear, this channel)", "(nonlinear, all channels)", "disk alpha",
              "disk +-deg"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print()
    header = ["controller", "force model", "loop", "GM up dB", "GM down dB", "PM deg", "at Hz", "DM s", "disk alpha",
              "peak abs S", "vs measured: max dB", "max deg", "points"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in linear_rows:
        print("| " + " | ".join(r) + " |")
    print()
    header = ["controller", "force model", "closed-loop poles", "least damped (zeta at Hz)", "slowest Re(s) 1/s"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in pole_rows:
        print("| " + " | ".join(r) + " |")
    print()
    header = ["controller", "force model", "multiloop disk alpha", "gain range dB", "phase +-deg", "at Hz",
              "coupled alpha", "smallest loop-at-a-time alpha", "nonlinear: all four at the low end",
              "T_T, a, b at the low end", "all four at the high end"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in vector_rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
