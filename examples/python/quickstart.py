"""Quickstart: the paper's scenario (Section V) flown from Python, its metrics and its position figure.

The figure goes to --out DIR, or to a new temporary folder when --out is not given (never into the working folder,
which may be the repository); the last line printed names it."""
import argparse, pathlib, tempfile
import matplotlib.pyplot as plt
import helitrack

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--out", type=pathlib.Path, default=None,
                    help="folder of the figure (default: a new temporary folder, printed)")
parser.add_argument("--duration", type=float, default=40.0, help="flight duration [s]")
args = parser.parse_args()

config = pathlib.Path(__file__).resolve().parents[2] / "config" / "paper_helix.yaml"
result = helitrack.simulate(helitrack.load_scenario(str(config), {"duration_s": args.duration}))
print({key: result.metrics[key] for key in ("rms_pos_error_last10s_m", "max_pos_error_after_gust_m")})

fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6))
for ax, axis in zip(axes, "xyz"):
    ax.plot(result["t_s"], result[f"{axis}_m"], label=axis)
    ax.plot(result["t_s"], result[f"{axis}_ref_m"], "--", label=f"{axis} reference")
    ax.set_ylabel(f"{axis} [m]")
    ax.legend(loc="upper right")
axes[-1].set_xlabel("t [s]")
temporary = args.out is None
if temporary:
    args.out = pathlib.Path(tempfile.mkdtemp(prefix="helitrack_quickstart_"))  # kept: the figure is the result
args.out.mkdir(parents=True, exist_ok=True)
fig.savefig(args.out / "quickstart_position.png", dpi=120)
print(f"figure: {args.out / 'quickstart_position.png'}"
      + (" (a new temporary folder; --out DIR writes elsewhere)" if temporary else ""))
