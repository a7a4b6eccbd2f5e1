#!/usr/bin/python3
"""Prints the compact table of docs/suite.md from a `helitrack suite` result: per scenario, each controller's RMS and
maximum position error, the share of samples with the rotor tilt a or b on its limit, and the tail-rotor travel.

Usage: /usr/bin/python3 tools/suite_table.py SUITE_DIR
"""
import json
import os
import sys


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    with open(os.path.join(argv[1], "suite.json")) as f:
        suite = json.load(f)
    controllers = suite["controller_names"]
    flights = {(f["scenario"], f["controller"]): f["metrics"] for f in suite["flights"]}
    scenarios = list(dict.fromkeys(f["scenario"] for f in suite["flights"]))
    print("Each cell: RMS / max position error [m], a or b on its limit [% of samples], T_T travel [N/s].\n")
    print("| scenario | " + " | ".join(controllers) + " |")
    print("|---|" + "---|" * len(controllers))
    for s in scenarios:
        cells = []
        for c in controllers:
            m = flights[(s, c)]
            cost = m["input_cost"]
            on_limit = 100.0 * max(cost["a"]["on_limit_fraction"], cost["b"]["on_limit_fraction"])
            cells.append(f"{m['rms_pos_error_m']:.3f} / {m['max_pos_error_m']:.2f}, {on_limit:.1f}, "
                         f"{cost['T_T']['travel_N_per_s']:.1f}" + (" FAILED" if m["failed"] else ""))
        print(f"| `{s}` | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv)
