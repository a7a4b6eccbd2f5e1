#!/usr/bin/env python3
"""Figures of `helitrack identify` (docs/identification.md): each fitted frequency response, measured (the points
below the coherence threshold faded) against the identified model, with its coherence; and, with --validate, each
checked output over its first window, measured against the model driven by the logged commands.

Usage: /usr/bin/python3 tools/plot_identify.py DIR   (writes DIR/responses.png and DIR/validation.png)
"""
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

OUTPUT_NAMES = ["gyro.x_radps", "gyro.y_radps", "gyro.z_radps", "accel.x_mps2", "accel.y_mps2", "accel.z_mps2",
                "gnss.velocity_north_mps", "gnss.velocity_east_mps", "gnss.velocity_down_mps"]


def plot_responses(doc, out):
    responses = [r for r in doc["responses"] if r["frequency_response"]]
    fig, axes = plt.subplots(3, len(responses), figsize=(3.2 * len(responses), 7.5), sharex=True,
                             height_ratios=[3, 3, 1.4], squeeze=False)
    for column, r in enumerate(responses):
        points = r["frequency_response"]
        f = [p["frequency_hz"] for p in points]
        fitted = [p["fitted"] for p in points]
        for row, (key, model_key) in enumerate((("magnitude_db", "model_magnitude_db"), ("phase_deg", "model_phase_deg"))):
            ax = axes[row][column]
            ax.semilogx(f, [p[key] for p in points], "o", ms=2.5, color="0.75")
            ax.semilogx([x for x, g in zip(f, fitted) if g], [p[key] for p, g in zip(points, fitted) if g], "o", ms=3,
                        label="measured")
            ax.semilogx(f, [p.get(model_key, float("nan")) for p in points], "-", lw=1.4, label="identified model")
            ax.grid(True, which="both", alpha=0.3)
        axes[0][column].set_title(f"{r['output']}\nfrom {r['input']}\nJ = {r['cost']:.1f}", fontsize=8)
        axes[2][column].semilogx(f, [p["coherence"] for p in points], "-", lw=1)
        axes[2][column].set_ylim(0, 1.05)
        axes[2][column].grid(True, which="both", alpha=0.3)
        axes[2][column].set_xlabel("frequency [Hz]")
    axes[0][0].set_ylabel("magnitude [dB]")
    axes[1][0].set_ylabel("phase [deg]")
    axes[2][0].set_ylabel("coherence")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_validation(doc, out):
    series = doc["validation"][0]["series"]
    theil = {o["output"]: o["theil"] for o in doc["validation"][0]["outputs"]}
    checked = [s for s in series if OUTPUT_NAMES[s["index"]] in theil]
    fig, axes = plt.subplots(len(checked), 1, figsize=(8, 1.9 * len(checked)), squeeze=False)
    for ax, s in zip(axes[:, 0], checked):
        name = OUTPUT_NAMES[s["index"]]
        ax.plot(s["time_s"], s["measured"], lw=1, label="measured")
        ax.plot(s["time_s"], s["model"], lw=1.2, label="identified model")
        ax.set_ylabel(name, fontsize=7)
        ax.set_title(f"Theil {theil[name]:.3f}", fontsize=8, loc="right")
        ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=7)
    axes[-1][0].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main():
    folder = pathlib.Path(sys.argv[1])
    doc = json.loads((folder / "identify.json").read_text())
    plot_responses(doc, folder / "responses.png")
    if doc.get("validation"):
        plot_validation(doc, folder / "validation.png")
    print(f"plot_identify: {folder}/responses.png" + (f", {folder}/validation.png" if doc.get("validation") else ""))


if __name__ == "__main__":
    main()
