#!/usr/bin/env python3
"""Bode and Nichols plots of `helitrack analyze` (docs/margins.md): every loop break's measured L(j w), the points
below the coherence threshold faded, the gain and phase crossovers and the margins marked.

Usage: /usr/bin/python3 tools/plot_analysis.py DIR   (writes DIR/bode_<loop>.png and DIR/nichols.png)
"""
import json
import math
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MIN_COHERENCE = 0.9


def plot_loop(loop, out):
    r = loop["response"]
    f, mag, phase, coh = r["frequency_hz"], r["magnitude_db"], r["phase_deg"], r["coherence"]
    good = [c >= MIN_COHERENCE for c in coh]
    fig, (ax_m, ax_p, ax_c) = plt.subplots(3, 1, sharex=True, figsize=(7, 8), height_ratios=[3, 3, 1.4])
    for ax, y in ((ax_m, mag), (ax_p, phase)):
        ax.semilogx(f, y, color="0.75", lw=1)
        ax.semilogx([x for x, g in zip(f, good) if g], [v for v, g in zip(y, good) if g], "o-", ms=3, lw=1.2)
        ax.grid(True, which="both", alpha=0.3)
    ax_m.axhline(0.0, color="k", lw=0.8)
    ax_p.axhline(-180.0, color="k", lw=0.8)
    m = loop["margins"] or {}
    title = loop["break"]
    if m.get("crossover_hz"):
        ax_m.axvline(m["crossover_hz"], color="tab:red", ls="--", lw=0.8)
        ax_p.axvline(m["crossover_hz"], color="tab:red", ls="--", lw=0.8)
        ax_p.annotate(f"PM {m['phase_margin_deg']:.1f} deg", (m["crossover_hz"], -180.0 + m["phase_margin_deg"]),
                      xytext=(8, -4), textcoords="offset points", color="tab:red")
        title += f": PM {m['phase_margin_deg']:.1f} deg at {m['crossover_hz']:.2f} Hz"
        if m.get("delay_margin_s"):
            title += f", DM {1e3 * m['delay_margin_s']:.1f} ms"
    for key, label in (("gain_margin_up", "GM"), ("gain_margin_down", "GM")):
        if m.get(key + "_hz"):
            ax_m.axvline(m[key + "_hz"], color="tab:green", ls=":", lw=0.8)
            ax_m.annotate(f"{label} {m[key + '_db']:+.1f} dB", (m[key + "_hz"], -m[key + "_db"]), xytext=(6, 4),
                          textcoords="offset points", color="tab:green")
    ax_m.set_ylabel("|L| [dB]")
    ax_p.set_ylabel("arg L [deg]")
    ax_c.semilogx(f, coh, color="tab:purple")
    ax_c.axhline(MIN_COHERENCE, color="k", lw=0.6, ls="--")
    ax_c.set_ylim(0.0, 1.05)
    ax_c.set_ylabel("coherence")
    ax_c.set_xlabel("frequency [Hz]")
    ax_m.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main():
    folder = pathlib.Path(sys.argv[1])
    doc = json.loads((folder / "analysis.json").read_text())
    fig, ax = plt.subplots(figsize=(6, 5))
    for loop in doc["loops"]:
        name = loop["break"].split(".")[-1]
        plot_loop(loop, folder / f"bode_{name}.png")
        r = loop["response"]
        keep = [c >= MIN_COHERENCE for c in r["coherence"]]
        ax.plot([p for p, k in zip(r["phase_deg"], keep) if k], [m for m, k in zip(r["magnitude_db"], keep) if k],
                ".-", label=name)
    ax.plot([-180.0], [0.0], "r+", ms=12)
    ax.set_xlabel("arg L [deg]")
    ax.set_ylabel("|L| [dB]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Nichols: the measured loops (coherence >= 0.9); the critical point at (-180, 0)", fontsize=9)
    fig.tight_layout()
    fig.savefig(folder / "nichols.png", dpi=110)
    print(f"plot_analysis: {folder}/bode_*.png, {folder}/nichols.png")


if __name__ == "__main__":
    main()
