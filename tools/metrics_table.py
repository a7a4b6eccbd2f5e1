#!/usr/bin/python3
"""Prints a Markdown table of the metrics of one or more `helitrack run` results folders.

Usage: /usr/bin/python3 tools/metrics_table.py [--label KEY] DIR [DIR ...]
  --label KEY   a dotted scenario key whose resolved value labels each row (e.g. controller.outer.sample_time_s);
                by default the folder name labels the row.
"""
import json
import os
import sys

COLUMNS = [
    ("rms_pos_error_last10s_m", "rms error last 10 s [m]", "{:.4f}"),
    ("max_pos_error_after_gust_m", "max error after gust [m]", "{:.4f}"),
    ("recovery_time_s", "recovery to 0.1 m [s]", "{:.2f}"),
    ("rms_pos_error_m", "rms error [m]", "{:.4f}"),
    ("max_pos_error_m", "max error [m]", "{:.4f}"),
    ("max_abs_a_rad", "max abs a [rad]", "{:.4f}"),
    ("max_abs_b_rad", "max abs b [rad]", "{:.4f}"),
    ("T_M_min_N", "T_M min [N]", "{:.2f}"),
    ("T_M_max_N", "T_M max [N]", "{:.2f}"),
    ("T_T_min_N", "T_T min [N]", "{:.2f}"),
    ("T_T_max_N", "T_T max [N]", "{:.2f}"),
    ("saturated_fraction", "saturated [%]", None),
    ("inputs_within_limits", "inputs within limits", None),
    ("failed", "failed", None),
]


def cell(key, value, fmt):
    if value is None:
        return "never" if key == "recovery_time_s" else "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if key == "saturated_fraction":
        return f"{100.0 * value:.1f}"
    return fmt.format(value)


def lookup(tree, dotted):
    for part in dotted.split("."):
        tree = tree[part]
    return tree


def main(argv):
    label_key = None
    if len(argv) > 2 and argv[1] == "--label":
        label_key, argv = argv[2], argv[:1] + argv[3:]
    if len(argv) < 2:
        sys.exit(__doc__)
    header = [label_key or "run"] + [c[1] for c in COLUMNS]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for d in argv[1:]:
        with open(os.path.join(d, "summary.json")) as f:
            s = json.load(f)
        label = str(lookup(s["scenario"], label_key)) if label_key else os.path.basename(os.path.normpath(d))
        m = s["metrics"]
        row = [label] + [cell(k, m.get(k), fmt) for k, _, fmt in COLUMNS]
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main(sys.argv)
