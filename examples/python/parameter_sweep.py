"""Parameter sweep: the paper's controller at several outer-loop sample times Delta t (controller.outer.
sample_time_s), the tracking error after the gust and in the last 10 s, as a figure and a CSV table."""
import argparse
import pathlib

import matplotlib.pyplot as plt

import helitrack

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("."), help="folder of the figure and table")
parser.add_argument("--duration", type=float, default=40.0, help="flight duration [s]")
parser.add_argument("--sample-times", type=float, nargs="+", default=[0.02, 0.05, 0.1, 0.15, 0.2, 0.25],
                    help="Delta t values [s], multiples of the inner loop's 0.005 s")
args = parser.parse_args()

config = pathlib.Path(__file__).resolve().parents[2] / "config" / "paper_helix.yaml"
scenario = helitrack.load_scenario(str(config), {"duration_s": args.duration})
rows = []
for dt in args.sample_times:
    scenario["controller.outer.sample_time_s"] = dt  # the --set key of the CLI
    metrics = helitrack.simulate(scenario).metrics
    rows.append((dt, metrics["rms_pos_error_last10s_m"], metrics["max_pos_error_after_gust_m"], metrics["failed"]))
    print(f"Delta t = {dt:.3f} s: rms error last 10 s {rows[-1][1]:.4f} m, "
          f"max after gust {rows[-1][2] if rows[-1][2] is not None else float('nan'):.4f} m")

args.out.mkdir(parents=True, exist_ok=True)
with open(args.out / "parameter_sweep.csv", "w") as table:
    table.write("sample_time_s,rms_pos_error_last10s_m,max_pos_error_after_gust_m,failed\n")
    for dt, rms, peak, failed in rows:
        table.write(f"{dt!r},{rms!r},{'' if peak is None else repr(peak)},{str(failed).lower()}\n")
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot([r[0] for r in rows], [r[1] for r in rows], "o-", label="rms error, last 10 s")
if all(r[2] is not None for r in rows):
    ax.plot([r[0] for r in rows], [r[2] for r in rows], "s-", label="max error after the gust")
ax.set_xlabel("outer-loop sample time Delta t [s]")
ax.set_ylabel("position error [m]")
ax.legend()
ax.grid(True, alpha=0.3)
fig.tight_layout()
fig.savefig(args.out / "parameter_sweep.png", dpi=120)
print(f"figure: {args.out / 'parameter_sweep.png'}, table: {args.out / 'parameter_sweep.csv'}")
